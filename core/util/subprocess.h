// Child processes, without a shell: argv[0] is looked up in PATH unless it holds a '/'.
// The child inherits the environment; its stdout and stderr are captured together, in an
// unlinked temporary file (so a chatty child never blocks on a full pipe); its stdin is a
// pipe that the caller's `feed` writes to, or /dev/null without one. SIGPIPE is blocked in
// the feeding thread while it writes, so a child that exits early makes Write return false
// instead of killing the caller.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace hair4d {

// The write end of a child's stdin.
class ProcessInput {
 public:
  ProcessInput(int fd, std::string program) : fd_(fd), program_(std::move(program)) {}
  // Writes all of `bytes`; false when the child closed its stdin (it exited, or stopped
  // reading). IoError naming the program on any other failure.
  bool Write(const std::string& bytes);

 private:
  int fd_;
  std::string program_;
};

struct ProcessResult {
  int exit_code = -1;  // the child's exit code; 128 + N when signal N ended it
  std::string output;  // its stdout and stderr, interleaved as written
};

// Runs `argv` (at least the program) to its end. `feed`, when set, writes the child's
// stdin, which is closed when it returns. When `feed` throws, the child is killed and
// waited for, and the exception goes on. IoError naming argv[0] when it cannot be started
// (e.g. "cannot run: No such file or directory").
ProcessResult RunProcess(const std::vector<std::string>& argv,
                         const std::function<void(ProcessInput&)>& feed = {});

}  // namespace hair4d
