perseus_module(NAME pipeline
  SRCS pipeline.cc
  DEPS perseus::slam perseus::mapping perseus::registration perseus::eval perseus::models
       perseus::io perseus::camera
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc)

perseus_test(NAME pipeline SRCS pipeline_test.cc DEPS perseus::pipeline perseus::sim TIMEOUT 600)
