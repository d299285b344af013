perseus_module(NAME util
  SRCS file_util.cc logging.cc progress.cc random.cc timer.cc
  DEPS Eigen3::Eigen fmt::fmt spdlog::spdlog Threads::Threads)

if(PERSEUS_BUILD_TESTS)
  add_library(perseus_test_main STATIC test_main.cc)
  target_link_libraries(perseus_test_main PUBLIC perseus::util GTest::gtest)
  target_compile_definitions(perseus_test_main PRIVATE
    PERSEUS_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()

perseus_test(NAME util SRCS check_test.cc bounded_queue_test.cc progress_test.cc random_test.cc
  file_util_test.cc statistics_test.cc html_test.cc
  DEPS perseus::util)
