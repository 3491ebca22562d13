#include "core/process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include "core/error.h"

extern char** environ;

namespace craft {
namespace {

using File = std::unique_ptr<FILE, int (*)(FILE*)>;

/// Starts argv with stdout and stderr into `out_fd`; returns the child's pid.
pid_t spawn(const std::vector<std::string>& argv, int out_fd) {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  if (posix_spawn_file_actions_init(&actions) != 0 || posix_spawnattr_init(&attributes) != 0) {
    throw Error(argv[0] + ": cannot start: out of memory");
  }
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDERR_FILENO);
  // A group of its own, so that a timeout also ends what the program started.
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned =
      posix_spawnp(&pid, argv[0].c_str(), &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (spawned != 0) throw Error(argv[0] + ": cannot start: " + std::strerror(spawned));
  return pid;
}

/// Waits for `pid` until `deadline`, then kills its group; returns the wait status.
int wait_until(pid_t pid, std::chrono::steady_clock::time_point deadline, bool& timed_out,
               const std::string& program) {
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) return status;
    if (done < 0 && errno != EINTR) {
      const std::string why = std::strerror(errno);
      ::kill(-pid, SIGKILL);
      throw Error(program + ": cannot wait for it: " + why);
    }
    if (!timed_out && std::chrono::steady_clock::now() > deadline) {
      ::kill(-pid, SIGKILL);
      timed_out = true;  // then reap it
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, double timeout_s) {
  CRAFT_DEMAND(!argv.empty(), "run_process needs a program");
  // The output goes to an unlinked temporary file, not a pipe: a chatty program cannot fill a
  // pipe and block while this waits for it.
  File out(std::tmpfile(), &std::fclose);
  if (!out) throw Error(argv[0] + ": cannot create a file for its output");
  const pid_t pid = spawn(argv, fileno(out.get()));
  ProcessResult result;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  const int status = wait_until(pid, deadline, result.timed_out, argv[0]);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  std::rewind(out.get());
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, out.get())) > 0) result.output.append(buffer, n);
  return result;
}

}  // namespace craft
