#include "perseus/sfm/subprocess.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "perseus/util/check.h"
#include "perseus/util/timer.h"

namespace perseus::sfm {

namespace {

bool IsExecutableFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

// Closes a FILE* on scope exit.
struct FileCloser {
  std::FILE* f;
  ~FileCloser() {
    if (f) std::fclose(f);
  }
};

}  // namespace

std::string FindExecutable(const std::string& name) {
  if (name.empty()) return {};
  if (name.find('/') != std::string::npos) return IsExecutableFile(name) ? name : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + name;
    if (IsExecutableFile(candidate)) return candidate;
  }
  return {};
}

SubprocessResult RunSubprocess(const std::vector<std::string>& argv, const std::string& log_path,
                               const std::function<void(const std::string&)>& on_line) {
  PERSEUS_REQUIRE(!argv.empty(), "no program to run");
  std::FILE* log = std::fopen(log_path.c_str(), "a");
  PERSEUS_CHECK(log != nullptr, "cannot open the log file {} ({})", log_path, std::strerror(errno));
  FileCloser log_closer{log};
  std::string command;
  for (const auto& a : argv) command += (command.empty() ? "" : " ") + a;
  std::fprintf(log, "\n$ %s\n", command.c_str());
  std::fflush(log);

  int fds[2];
  PERSEUS_CHECK(::pipe2(fds, O_CLOEXEC) == 0, "cannot create a pipe ({})", std::strerror(errno));
  // Everything the child needs is prepared before fork: only async-signal-safe calls after it.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  Stopwatch watch;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    PERSEUS_THROW_INPUT("cannot start {} ({})", argv[0], std::strerror(errno));
  }
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execvp(args[0], args.data());
    const char msg[] = "perseus: exec failed\n";
    [[maybe_unused]] ssize_t n = ::write(STDERR_FILENO, msg, sizeof(msg) - 1);
    ::_exit(127);
  }
  ::close(fds[1]);

  SubprocessResult result;
  std::string pending;
  bool exec_marker = false;
  auto emit = [&](const std::string& line) {
    if (line == "perseus: exec failed") exec_marker = true;
    std::fprintf(log, "%s\n", line.c_str());
    if (on_line) on_line(line);
  };
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == '\n' || buf[i] == '\r') {
        if (!pending.empty() || buf[i] == '\n') emit(pending);
        pending.clear();
      } else {
        pending += buf[i];
      }
    }
    std::fflush(log);
  }
  if (!pending.empty()) emit(pending);
  ::close(fds[0]);

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.seconds = watch.ElapsedSeconds();
  if (WIFEXITED(status)) {
    result.exit_code = WEXITSTATUS(status);
    result.exec_failed = result.exit_code == 127 && exec_marker;
  } else if (WIFSIGNALED(status)) {
    result.exit_code = 128 + WTERMSIG(status);
  }
  std::fprintf(log, "[exit code %d after %.1f s]\n", result.exit_code, result.seconds);
  return result;
}

}  // namespace perseus::sfm
