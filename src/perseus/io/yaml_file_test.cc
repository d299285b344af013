#include "perseus/io/yaml_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& path) {
  try {
    LoadYamlFile(path, "run configuration");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlFile, ReadsAMapAndAnEmptyFile) {
  const std::string dir = testing::TempDir();
  WriteTextFileAtomically(dir + "/ok.yaml", "slam: {window: 30}\n");
  EXPECT_EQ(LoadYamlFile(dir + "/ok.yaml", "run configuration")["slam"]["window"].as<int>(), 30);
  WriteTextFileAtomically(dir + "/empty.yaml", "# only a comment\n");
  EXPECT_TRUE(LoadYamlFile(dir + "/empty.yaml", "run configuration").IsNull());
}

TEST(YamlFile, MissingAndMalformedFilesNameTheFile) {
  const std::string dir = testing::TempDir();
  EXPECT_EQ(ErrorOf(dir + "/none.yaml"), "run configuration: " + dir + "/none.yaml does not exist");
  WriteTextFileAtomically(dir + "/bad.yaml", "slam: [1, 2\n");
  const std::string e = ErrorOf(dir + "/bad.yaml");
  EXPECT_THAT(e, HasSubstr(dir + "/bad.yaml: not a valid YAML run configuration ("));
  EXPECT_THAT(e, HasSubstr("line"));  // the parser's position
}

}  // namespace
}  // namespace perseus
