set(PERSEUS_MODELS_SRCS model_card.cc network.cc onnx_network.cc input_blob.cc
  network_models.cc canonical_view.cc precomputed.cc overlay.cc frame_list.cc)
if(PERSEUS_HAVE_TORCH)
  list(APPEND PERSEUS_MODELS_SRCS torchscript_network.cc)
else()
  list(APPEND PERSEUS_MODELS_SRCS torchscript_unavailable.cc)
endif()

perseus_module(NAME models
  SRCS ${PERSEUS_MODELS_SRCS}
  DEPS perseus::io perseus::camera perseus::util opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS opencv_dnn yaml-cpp nlohmann_json::nlohmann_json)
if(PERSEUS_HAVE_TORCH)
  target_link_libraries(perseus_models PRIVATE ${TORCH_LIBRARIES})
endif()

perseus_test(NAME models SRCS model_card_test.cc network_test.cc models_test.cc canonical_view_test.cc
  precomputed_test.cc
  DEPS perseus::models)
perseus_benchmark(SRCS models_benchmark.cc DEPS perseus::models)
if(PERSEUS_BUILD_BENCHMARKS)
  # The benchmark executable is made in the top-level directory, so set it there.
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/models_benchmark.cc
    DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY COMPILE_DEFINITIONS
    PERSEUS_MODELS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Preprocesses simulated datasets exactly as at run time, for training/train.py.
add_executable(perseus_prepare_training_data tools/prepare_training_data_main.cc)
target_link_libraries(perseus_prepare_training_data PRIVATE perseus::models CLI11::CLI11)

# perseus infer end to end on the fixtures (one image; the error path of an unimportable model).
if(PERSEUS_BUILD_TESTS)
  set(fixtures ${CMAKE_CURRENT_SOURCE_DIR}/testdata)
  add_test(NAME cli_infer_segmentation
    COMMAND perseus infer --model ${fixtures}/tiny_seg.yaml --input ${fixtures}/tiny_input.png
            --out ${CMAKE_CURRENT_BINARY_DIR}/infer_seg)
  set_tests_properties(cli_infer_segmentation PROPERTIES
    PASS_REGULAR_EXPRESSION "tiny-seg: 1 frames")
  add_test(NAME cli_infer_depth
    COMMAND perseus infer --model ${fixtures}/tiny_depth.yaml --input ${fixtures}/tiny_input.png
            --out ${CMAKE_CURRENT_BINARY_DIR}/infer_depth)
  set_tests_properties(cli_infer_depth PROPERTIES PASS_REGULAR_EXPRESSION "tiny-depth: 1 frames")
  add_test(NAME cli_infer_unsupported_op_fails
    COMMAND perseus infer --model ${fixtures}/layernorm_op.yaml --input ${fixtures}/tiny_input.png
            --out ${CMAKE_CURRENT_BINARY_DIR}/infer_bad)
  set_tests_properties(cli_infer_unsupported_op_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: .*cannot be imported by OpenCV.*LayerNormalization")
endif()
