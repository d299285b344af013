// Running an external program (COLMAP) as a child process: its stdout and stderr are merged,
// split into lines, appended to a log file and handed to a callback (progress parsing), so a long
// step is visible while it runs and its whole output is kept for the user.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace perseus::sfm {

struct SubprocessResult {
  int exit_code = 0;         // the program's exit status; 128 + N when killed by signal N
  bool exec_failed = false;  // the program could not be started (exit_code is then 127)
  double seconds = 0;        // wall time
};

// Runs argv[0] (a path or a name looked up on PATH) with the arguments argv[1..], appending
// every output line to `log_path` (created if missing; a header line names the command) and
// calling `on_line` for each line ('\r' also ends a line). Blocks until the program exits.
// Throws InputError if argv is empty or the log cannot be opened.
SubprocessResult RunSubprocess(const std::vector<std::string>& argv, const std::string& log_path,
                               const std::function<void(const std::string& line)>& on_line = {});

// The executable that `name` refers to: `name` itself when it contains a '/', else the first
// executable file called `name` in the folders of $PATH. Empty when there is none.
std::string FindExecutable(const std::string& name);

}  // namespace perseus::sfm
