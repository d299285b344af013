# Registration (layer 6): placing maps and trajectories in another frame.
# Add sources to REGISTRATION_SRCS and tests below as the module grows.
set(REGISTRATION_SRCS
  point_index.cc
  icp.cc
  hand_eye.cc
  trajectory_alignment.cc
)
perseus_module(NAME registration
  SRCS ${REGISTRATION_SRCS}
  DEPS perseus::io perseus::geometry Eigen3::Eigen
  PRIVATE_DEPS perseus_nanoflann TBB::tbb)

perseus_test(NAME icp SRCS icp_test.cc point_index_test.cc DEPS perseus::registration)
perseus_test(NAME alignment SRCS hand_eye_test.cc trajectory_alignment_test.cc
  DEPS perseus::registration opencv_calib3d)
