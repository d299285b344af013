#include "perseus/util/progress.h"

#include <cstdio>
#include <functional>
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

// What a reporter in plain mode (a line at every update) writes while `work` runs it.
std::string PlainOutput(const std::string& label, int64_t total,
                        const std::function<void(ProgressReporter&)>& work) {
  char* buffer = nullptr;
  size_t size = 0;
  std::FILE* stream = open_memstream(&buffer, &size);
  EXPECT_NE(stream, nullptr);
  {
    ProgressOptions options;
    options.stream = stream;
    options.plain_interval_s = 0.0;
    ProgressReporter progress(label, total, options);
    EXPECT_FALSE(progress.is_terminal());
    work(progress);
  }
  std::fclose(stream);
  const std::string text(buffer, size);
  std::free(buffer);
  return text;
}

TEST(ProgressReporter, PlainModeWritesLinesWithoutControlCharacters) {
  const std::string text = PlainOutput("work", 3, [](ProgressReporter& progress) {
    for (int i = 0; i < 3; ++i) progress.Increment();
    progress.Finish("done");
  });
  EXPECT_THAT(text, HasSubstr("3/3"));
  EXPECT_THAT(text, HasSubstr("done"));
  EXPECT_EQ(text.find('\r'), std::string::npos);
}

TEST(ProgressReporter, TheCompletedStateIsDrawnOnce) {
  const std::string text = PlainOutput("work", 2, [](ProgressReporter& progress) {
    progress.Update(1);
    progress.Update(2);
    progress.Finish();
  });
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
