perseus_module(NAME geometry
  SRCS so3.cc se3.cc sim3.cc trajectory.cc umeyama.cc
  DEPS perseus::util Eigen3::Eigen)

perseus_test(NAME geometry
  SRCS so3_test.cc se3_test.cc sim3_test.cc trajectory_test.cc umeyama_test.cc
       principal_axes_test.cc
  DEPS perseus::geometry)
perseus_benchmark(SRCS geometry_benchmark.cc DEPS perseus::geometry)
