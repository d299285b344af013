# Modules in layer order (DESIGN §2): each links only to modules earlier in this list.
# A module is a folder with a CMakeLists.txt calling perseus_module(); adding one is one word here.
set(PERSEUS_MODULES
  util          # 0 checks, logging, timers, queues, progress, random
  geometry      # 1 SE3, Sim3, Umeyama, trajectories
  camera        # 2 camera models, calibration, preprocessing
  io            # 3 frame sources and file formats
  models        # 4 segmentation and depth networks
  sim           # 4 phantom simulator
  slam          # 5 dense SLAM
  mapping       # 6 segmented point clouds
  registration  # 6 hand-eye, trajectory alignment, ICP
  eval          # 7 metrics against ground truth
  sfm           # 7 structure from motion through COLMAP (a baseline)
  pipeline      # 8 a whole run
)
foreach(module ${PERSEUS_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
