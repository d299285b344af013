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

// Sorts strings in natural order ("frame2" < "frame10").
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace perseus
