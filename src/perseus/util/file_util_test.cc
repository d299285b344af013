#include "perseus/util/file_util.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

namespace fs = std::filesystem;

TEST(FileUtil, AtomicWriteLeavesOldFileWhenWriterThrows) {
  const std::string path = testing::TempDir() + "/out.txt";
  WriteTextFileAtomically(path, "first");
  EXPECT_EQ(ReadTextFile(path), "first");
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const std::string& tmp) {
                                     std::ofstream(tmp) << "half";
                                     throw InputError("interrupted");
                                   }),
               InputError);
  EXPECT_EQ(ReadTextFile(path), "first");
  // No temporary file is left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(testing::TempDir())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(FileUtil, MissingFileErrorNamesPath) {
  try {
    ReadTextFile("/nonexistent/calib.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/calib.yaml"), std::string::npos);
  }
}

TEST(FileUtil, StagedFolderReplacesTheTargetOnlyWhenCommitted) {
  namespace fs = std::filesystem;
  const std::string target = testing::TempDir() + "/out";
  fs::create_directories(target);
  std::ofstream(target + "/old.txt") << "old";
  {
    StagedFolder staged(target, "test");
    std::ofstream(staged.path() + "/new.txt") << "new";
    EXPECT_TRUE(fs::exists(staged.path()));
  }  // not committed: the staging folder goes, the old output stays
  EXPECT_TRUE(fs::exists(target + "/old.txt"));
  for (const auto& e : fs::directory_iterator(testing::TempDir())) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
  {
    StagedFolder staged(target + "/", "test");
    EXPECT_EQ(staged.target(), fs::absolute(target).lexically_normal().string());
    std::ofstream(staged.path() + "/new.txt") << "new";
    staged.Commit();
  }
  EXPECT_TRUE(fs::exists(target + "/new.txt"));
  EXPECT_FALSE(fs::exists(target + "/old.txt"));
}

TEST(FileUtil, NaturalOrder) {
  std::vector<std::string> names = {"f10.png", "f2.png", "f1.png", "f02.png", "a.png"};
  std::sort(names.begin(), names.end(), NaturalLess);
  EXPECT_EQ(names, (std::vector<std::string>{"a.png", "f1.png", "f2.png", "f02.png", "f10.png"}));
}

TEST(FileUtil, UnwritableDirectoryIsAnInputError) {
  const std::string file = testing::TempDir() + "/plain_file";
  WriteTextFileAtomically(file, "x");
  EXPECT_THROW(EnsureWritableDirectory(file + "/sub"), InputError);
}

}  // namespace
}  // namespace perseus
