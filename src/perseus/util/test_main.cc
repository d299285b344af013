// The main() of every PERSEUS test executable: per-test temporary folders and a log line with
// the test's seed when a test fails, so a failure can be replayed.
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>

#include <gtest/gtest.h>

#include "perseus/util/logging.h"
#include "perseus/util/testing.h"

namespace perseus::testing {
namespace {

std::string CurrentTestName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info == nullptr) return "no_test";
  return std::string(info->test_suite_name()) + "." + info->name();
}

std::filesystem::path TempRoot() {
  return std::filesystem::temp_directory_path() / ("perseus_test_" + std::to_string(getpid()));
}

class SeedListener : public ::testing::EmptyTestEventListener {
  void OnTestEnd(const ::testing::TestInfo& info) override {
    const std::filesystem::path dir = TempRoot() / CurrentTestName();
    if (info.result()->Failed()) {
      std::cerr << "[ seed     ] " << CurrentTestName() << " used seed " << TestSeed()
                << "; its files are kept in " << dir << "\n";
    } else {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    if (unit.Passed()) {
      std::error_code ec;
      std::filesystem::remove_all(TempRoot(), ec);
    }
  }
};

}  // namespace

uint64_t TestSeed() { return MixSeed(std::hash<std::string>{}(CurrentTestName())); }

std::string TempDir() {
  const std::filesystem::path dir = TempRoot() / CurrentTestName();
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string SourceDir() {
  if (const char* env = std::getenv("PERSEUS_SOURCE_DIR")) return env;
  return PERSEUS_SOURCE_DIR_DEFAULT;
}

}  // namespace perseus::testing

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  perseus::InitLogging(perseus::LogLevel::kQuiet);
  ::testing::UnitTest::GetInstance()->listeners().Append(new perseus::testing::SeedListener);
  return RUN_ALL_TESTS();
}
