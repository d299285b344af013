perseus_module(NAME eval
  SRCS surface_metrics.cc trajectory_metrics.cc segmentation_precision.cc placement.cc timing.cc
       heatmap.cc keyframe_views_io.cc evaluate.cc
  DEPS perseus::registration perseus::io perseus::camera perseus::geometry opencv_core
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)

perseus_test(NAME eval
  SRCS surface_metrics_test.cc trajectory_metrics_test.cc segmentation_precision_test.cc
       placement_test.cc timing_test.cc evaluate_test.cc
  DEPS perseus::eval opencv_imgcodecs)
perseus_benchmark(SRCS eval_benchmark.cc DEPS perseus::eval)
