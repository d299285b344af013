#include "perseus/sfm/subprocess.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::sfm {
namespace {

using ::testing::HasSubstr;

TEST(Subprocess, StreamsStdoutAndStderrLinesIntoTheLogAndCallback) {
  const std::string log = testing::TempDir() + "/x.log";
  std::vector<std::string> lines;
  const SubprocessResult r = RunSubprocess(
      {"/bin/sh", "-c", "echo 'Processed file [1/2]'; echo oops >&2; printf 'a\\rb'; exit 3"}, log,
      [&](const std::string& l) { lines.push_back(l); });
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_FALSE(r.exec_failed);
  EXPECT_THAT(lines, ::testing::ElementsAre("Processed file [1/2]", "oops", "a", "b"));
  const std::string text = ReadTextFile(log);
  EXPECT_THAT(text, HasSubstr("$ /bin/sh -c"));
  EXPECT_THAT(text, HasSubstr("oops\n"));
  EXPECT_THAT(text, HasSubstr("[exit code 3"));
}

TEST(Subprocess, AProgramThatDoesNotExistIsReported) {
  const SubprocessResult r =
      RunSubprocess({"/nonexistent/perseus-no-such-program"}, testing::TempDir() + "/x.log");
  EXPECT_TRUE(r.exec_failed);
  EXPECT_EQ(r.exit_code, 127);
}

TEST(Subprocess, FindExecutableSearchesPath) {
  EXPECT_EQ(FindExecutable("sh").empty(), false);
  EXPECT_EQ(FindExecutable("perseus-no-such-program-xyz"), "");
  EXPECT_EQ(FindExecutable("/bin/sh"), "/bin/sh");
  EXPECT_EQ(FindExecutable("/nonexistent/sh"), "");
}

}  // namespace
}  // namespace perseus::sfm
