perseus_module(NAME mapping
  SRCS segmented_map.cc map_picture.cc map_viewer.cc
  DEPS perseus::io perseus::camera opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_ximgproc TBB::tbb nlohmann_json::nlohmann_json)

perseus_test(NAME mapping SRCS segmented_map_test.cc map_picture_test.cc map_viewer_test.cc
  DEPS perseus::mapping nlohmann_json::nlohmann_json)
