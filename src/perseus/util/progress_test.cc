#include "perseus/util/progress.h"

#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace perseus {
namespace {

using ::testing::HasSubstr;

TEST(ProgressReporter, LineShowsBarCountAndStatus) {
  ProgressReporter progress("simulate", 10, ProgressOptions{nullptr});
  progress.Update(5, "frame 5");
  const std::string line = progress.Line("frame 5");
  EXPECT_THAT(line, HasSubstr("simulate"));
  EXPECT_THAT(line, HasSubstr("5/10"));
  EXPECT_THAT(line, HasSubstr("frame 5"));
  EXPECT_THAT(line, HasSubstr("[###############...............]"));
}

TEST(ProgressReporter, PlainModeWritesLinesWithoutControlCharacters) {
  char* buffer = nullptr;
  size_t size = 0;
  std::FILE* stream = open_memstream(&buffer, &size);
  ASSERT_NE(stream, nullptr);
  {
    ProgressOptions options;
    options.stream = stream;
    options.plain_interval_s = 0.0;
    ProgressReporter progress("work", 3, options);
    EXPECT_FALSE(progress.is_terminal());
    for (int i = 0; i < 3; ++i) progress.Increment();
    progress.Finish("done");
  }
  std::fclose(stream);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_THAT(text, HasSubstr("3/3"));
  EXPECT_THAT(text, HasSubstr("done"));
  EXPECT_EQ(text.find('\r'), std::string::npos);
}

TEST(ProgressReporter, TheCompletedStateIsDrawnOnce) {
  char* buffer = nullptr;
  size_t size = 0;
  std::FILE* stream = open_memstream(&buffer, &size);
  ASSERT_NE(stream, nullptr);
  {
    ProgressOptions options;
    options.stream = stream;
    options.plain_interval_s = 0.0;
    ProgressReporter progress("work", 2, options);
    progress.Update(1);
    progress.Update(2);
    progress.Finish();
  }
  std::fclose(stream);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_EQ(text.find("2/2"), text.rfind("2/2")) << text;
  EXPECT_NE(text.find("1/2"), std::string::npos) << text;
}

TEST(ProgressReporter, ClampsToTotal) {
  ProgressReporter progress("x", 4, ProgressOptions{nullptr});
  progress.Update(10);
  EXPECT_EQ(progress.done(), 4);
}

}  // namespace
}  // namespace perseus
