perseus_module(NAME mapping
  SRCS segmented_map.cc
  DEPS perseus::io perseus::camera opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_ximgproc TBB::tbb)

perseus_test(NAME mapping SRCS segmented_map_test.cc DEPS perseus::mapping)
