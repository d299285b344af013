perseus_module(NAME pipeline
  SRCS pipeline.cc run_config.cc fiducials.cc benchmark.cc report.cc live_view.cc
  DEPS perseus::sfm perseus::slam perseus::mapping perseus::registration perseus::eval perseus::models perseus::sim
       perseus::io perseus::camera
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp opencv_imgproc opencv_imgcodecs
               PkgConfig::CPPHTTPLIB)

perseus_test(NAME pipeline SRCS pipeline_test.cc DEPS perseus::pipeline perseus::sim TIMEOUT 600)
perseus_test(NAME benchmark SRCS benchmark_test.cc DEPS perseus::pipeline nlohmann_json::nlohmann_json)
perseus_test(NAME fiducials SRCS fiducials_test.cc DEPS perseus::pipeline perseus::eval)
perseus_test(NAME run_config SRCS run_config_test.cc DEPS perseus::pipeline)
perseus_test(NAME report SRCS report_test.cc DEPS perseus::pipeline)
perseus_test(NAME live_view SRCS live_view_test.cc
  DEPS perseus::pipeline PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json)
perseus_benchmark(SRCS live_view_benchmark.cc DEPS perseus::pipeline)
