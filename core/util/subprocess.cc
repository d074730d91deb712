#include "core/util/subprocess.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/util/error.h"

extern char** environ;

namespace hair4d {
namespace {

// A file descriptor, closed when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() { Close(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  void Reset(int fd) {
    Close();
    fd_ = fd;
  }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

// Blocks SIGPIPE in this thread while alive; a SIGPIPE that a write to a closed pipe raised
// meanwhile is consumed before the old mask comes back.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeBlock() {
    sigset_t pending;
    sigpending(&pending);
    if (!was_pending_ && sigismember(&pending, SIGPIPE) == 1) {
      const timespec zero{0, 0};
      while (sigtimedwait(&pipe_, nullptr, &zero) < 0 && errno == EINTR) {
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipe_;
  sigset_t old_;
  bool was_pending_ = false;
};

std::string ErrnoText(int err) { return std::strerror(err); }

// An unlinked temporary file for the child's output.
int OpenCaptureFile(const std::string& program) {
  std::string pattern = (std::filesystem::temp_directory_path() / "hair4d-output-XXXXXX").string();
  const int fd = ::mkostemp(pattern.data(), O_CLOEXEC);
  if (fd < 0) throw IoError(program, "cannot make a file for its output: " + ErrnoText(errno));
  ::unlink(pattern.c_str());
  return fd;
}

std::string ReadAll(int fd) {
  std::string text;
  ::lseek(fd, 0, SEEK_SET);
  char buffer[65536];
  ssize_t n;
  while ((n = ::read(fd, buffer, sizeof(buffer))) > 0) text.append(buffer, static_cast<size_t>(n));
  return text;
}

int WaitForExit(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Starts `argv` with stdin from `stdin_fd` (or /dev/null when < 0) and stdout and stderr
// to `output_fd`, with an empty signal mask; returns its pid.
pid_t Spawn(const std::vector<std::string>& argv, int stdin_fd, int output_fd) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdin_fd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  }
  posix_spawn_file_actions_adddup2(&actions, output_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, output_fd, STDERR_FILENO);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK);

  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, &attributes, args.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw IoError(argv[0], "cannot run: " + ErrnoText(rc));
  return pid;
}

}  // namespace

bool ProcessInput::Write(const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EPIPE) return false;
    if (n < 0) throw IoError(program_, "cannot write to its input: " + ErrnoText(errno));
    done += static_cast<size_t>(n);
  }
  return true;
}

ProcessResult RunProcess(const std::vector<std::string>& argv,
                         const std::function<void(ProcessInput&)>& feed) {
  if (argv.empty() || argv[0].empty()) throw IoError("(no program)", "nothing to run");
  const Fd output(OpenCaptureFile(argv[0]));
  Fd read_end, write_end;
  if (feed) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      throw IoError(argv[0], "cannot make a pipe for its input: " + ErrnoText(errno));
    }
    read_end.Reset(fds[0]);
    write_end.Reset(fds[1]);
  }
  const pid_t pid = Spawn(argv, read_end.get(), output.get());
  read_end.Close();
  if (feed) {
    try {
      const SigpipeBlock block;
      ProcessInput input(write_end.get(), argv[0]);
      feed(input);
    } catch (...) {
      write_end.Close();
      ::kill(pid, SIGKILL);
      WaitForExit(pid);
      throw;
    }
    write_end.Close();
  }
  ProcessResult result;
  result.exit_code = WaitForExit(pid);
  result.output = ReadAll(output.get());
  return result;
}

}  // namespace hair4d
