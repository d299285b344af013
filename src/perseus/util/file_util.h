// Filesystem helpers: atomic output (DESIGN §3: an interrupted run never leaves a half-written
// file) and checks with one-line messages naming the path.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace perseus {

// Calls write(tmp_path) with a temporary path next to `path`, then renames it onto `path`.
// If write throws, the temporary file is removed and `path` is left as it was.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);

// Writes `text` to `path` atomically.
void WriteTextFileAtomically(const std::string& path, const std::string& text);

// Reads a whole file; throws InputError naming the path if it cannot be read.
std::string ReadTextFile(const std::string& path);

// Throws InputError("<what>: <path> does not exist" / "is not a regular file").
void CheckFileExists(const std::string& path, const std::string& what);

// Creates the directory (and parents); throws InputError naming it if that fails or if it is
// not writable.
void EnsureWritableDirectory(const std::string& path);

// An output folder written atomically: everything goes into a staging folder beside `target`
// (`<target>.partial-<pid>`, created empty), and Commit() renames it onto `target`, replacing an
// older folder there. Destroyed uncommitted (an error, an exception), the staging folder is
// removed, so an interrupted run leaves no half-written output. `what` prefixes the errors
// ("run", "sfm").
class StagedFolder {
 public:
  StagedFolder(const std::string& target, const std::string& what);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::string& path() const { return staging_; }   // write here
  const std::string& target() const { return target_; }  // absolute
  void Commit();

 private:
  std::string target_, staging_, what_;
  bool committed_ = false;
};

// Sorts strings in natural order ("frame2" < "frame10").
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace perseus
