perseus_module(NAME mapping
  SRCS segmented_map.cc map_picture.cc
  DEPS perseus::io perseus::camera opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_ximgproc TBB::tbb)

perseus_test(NAME mapping SRCS segmented_map_test.cc map_picture_test.cc DEPS perseus::mapping)
