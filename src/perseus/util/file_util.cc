#include "perseus/util/file_util.h"

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "perseus/util/check.h"

namespace perseus {

namespace fs = std::filesystem;

void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write) {
  const fs::path target(path);
  // Keep the extension last: some writers (OpenCV) pick the format from it.
  const fs::path tmp = target.parent_path() /
                       (".tmp_" + std::to_string(getpid()) + "_" + target.filename().string());
  try {
    write(tmp.string());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    PERSEUS_THROW_INPUT("{}: cannot write the file ({})", path, ec.message());
  }
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    PERSEUS_CHECK(out.good(), "{}: cannot open for writing", path);
    out << text;
    out.close();
    PERSEUS_CHECK(!out.fail(), "{}: write failed (disk full?)", path);
  });
}

std::string ReadTextFile(const std::string& path) {
  CheckFileExists(path, "file");
  std::ifstream in(path, std::ios::binary);
  PERSEUS_CHECK(in.good(), "{}: cannot be opened for reading", path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void CheckFileExists(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) PERSEUS_THROW_INPUT("{}: {} does not exist", what, path);
  if (!fs::is_regular_file(path, ec)) {
    PERSEUS_THROW_INPUT("{}: {} is not a regular file", what, path);
  }
}

void EnsureWritableDirectory(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path)) {
    PERSEUS_THROW_INPUT("{}: cannot create the output folder ({})", path,
                        ec ? ec.message() : "exists and is not a folder");
  }
  if (access(path.c_str(), W_OK) != 0) {
    PERSEUS_THROW_INPUT("{}: the output folder is not writable", path);
  }
}

StagedFolder::StagedFolder(const std::string& target, const std::string& what) : what_(what) {
  namespace fs = std::filesystem;
  const fs::path out = fs::absolute(target).lexically_normal();
  const fs::path t = out.filename().empty() ? out.parent_path() : out;
  target_ = t.string();
  EnsureWritableDirectory(t.parent_path().string());
  staging_ = target_ + ".partial-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(staging_, ec);
  EnsureWritableDirectory(staging_);
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

void StagedFolder::Commit() {
  namespace fs = std::filesystem;
  PERSEUS_REQUIRE(!committed_);
  std::error_code ec;
  const std::string old = target_ + ".old-" + std::to_string(::getpid());
  const bool existed = fs::exists(target_);
  if (existed) {
    fs::rename(target_, old, ec);
    PERSEUS_CHECK(!ec, "{}: cannot replace the output folder {} ({})", what_, target_,
                  ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (existed) fs::rename(old, target_);
    PERSEUS_THROW_INPUT("{}: cannot move the results into {} ({})", what_, target_, ec.message());
  }
  committed_ = true;
  if (existed) fs::remove_all(old, ec);
}

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      // Compare numbers by length after stripping leading zeros, then lexically.
      size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace perseus
