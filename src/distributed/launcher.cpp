#include "distributed/launcher.h"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <thread>

#include "core/error.h"
#include "distributed/world.h"

extern char** environ;

namespace craft::distributed {

namespace {

pid_t spawn_worker(const LocalLaunch& launch, const WorldSpec& world) {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    const size_t eq = entry.find('=');
    if (eq != std::string::npos) env[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  for (const auto& [name, value] : world_environment(world)) env[name] = value;
  if (launch.threads_per_worker > 0 && env.count("CRAFT_NUM_THREADS") == 0) {
    env["CRAFT_NUM_THREADS"] = std::to_string(launch.threads_per_worker);
  }
  std::vector<std::string> env_strings;
  for (const auto& [name, value] : env) env_strings.push_back(name + "=" + value);
  std::vector<char*> envp, argv;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args = launch.argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  // Each worker in its own process group: a Ctrl-C at the terminal reaches the launcher only,
  // which passes it on once (a worker's second stop signal would end it without last.pt).
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), nullptr, &attributes, argv.data(), envp.data());
  posix_spawnattr_destroy(&attributes);
  if (rc != 0) {
    throw Error("craft train --nproc: cannot start rank " + std::to_string(world.rank) + " (" +
                args[0] + "): " + std::strerror(rc));
  }
  return pid;
}

std::string describe_end(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  return "exited with status " + std::to_string(WEXITSTATUS(status));
}

// The signal the launcher got (SIGINT, SIGTERM, SIGHUP), to pass on to the workers: a job
// scheduler that cancels the launcher must not leave its workers training.
volatile std::sig_atomic_t g_signal = 0;

void note_signal(int sig) {
  g_signal = sig;
}

/// The workers of one launch, by pid, and what ending them takes.
class Workers {
 public:
  explicit Workers(const LocalLaunch& launch) : launch_(launch) {}

  void start() {
    WorldSpec world;
    world.world_size = launch_.nproc;
    world.master_addr = "127.0.0.1";
    world.master_port = free_local_port();
    world.launcher = "craft --nproc";
    for (int r = 0; r < launch_.nproc; ++r) {
      world.rank = r;
      world.local_rank = r;
      try {
        rank_of_[spawn_worker(launch_, world)] = r;
      } catch (const Error&) {
        stop_all(SIGKILL);
        reap_all();
        throw;
      }
    }
  }

  /// Waits for every worker; returns the launch's exit status.
  int wait() {
    while (!rank_of_.empty()) {
      if (g_signal != 0) fail_all(g_signal, "the launcher got signal");
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid < 0 && errno == ECHILD) {  // workers we can no longer wait for
        std::fprintf(stderr, "craft train: lost track of %zu worker(s)\n", rank_of_.size());
        return 1;
      }
      if (pid > 0) {
        ended(pid, status);
      } else if (failed_ && !killed_ && std::chrono::steady_clock::now() >= deadline_) {
        for (const auto& [worker, rank] : rank_of_) {
          std::fprintf(stderr,
                       "craft train: rank %d did not end within %.0f s of the failure; "
                       "stopping it\n",
                       rank, launch_.grace_s);
        }
        stop_all(SIGKILL);
        killed_ = true;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    return result_;
  }

 private:
  void ended(pid_t pid, int status) {
    const auto it = rank_of_.find(pid);
    if (it == rank_of_.end()) return;
    const int rank = it->second;
    rank_of_.erase(it);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    // A rank that stopped cleanly on the signal passed on: the launch ends with its status.
    if (passed_on_ != 0 && WIFEXITED(status) && WEXITSTATUS(status) == 128 + passed_on_) return;
    std::fprintf(stderr, "craft train: rank %d of %d %s\n", rank, launch_.nproc,
                 describe_end(status).c_str());
    if (!failed_) start_grace(WIFEXITED(status) ? WEXITSTATUS(status) : 1);
  }

  void fail_all(int sig, const char* why) {
    g_signal = 0;
    std::fprintf(stderr, "craft train: %s %d; passing it to the workers\n", why, sig);
    stop_all(sig);
    if (!failed_) {
      start_grace(128 + sig);
      if (sig == SIGINT || sig == SIGTERM) passed_on_ = sig;  // the workers stop cleanly on it
    }
  }

  void start_grace(int status) {
    failed_ = true;
    result_ = status;
    deadline_ = std::chrono::steady_clock::now() +
                std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                    std::chrono::duration<double>(launch_.grace_s));
  }

  void stop_all(int sig) {
    for (const auto& entry : rank_of_) ::kill(entry.first, sig);
  }

  void reap_all() {
    for (const auto& entry : rank_of_) {
      int status = 0;
      ::waitpid(entry.first, &status, 0);
    }
    rank_of_.clear();
  }

  const LocalLaunch& launch_;
  std::map<pid_t, int> rank_of_;
  bool failed_ = false;
  bool killed_ = false;
  int passed_on_ = 0;  ///< the stop signal passed to the workers, 0 = none
  int result_ = 0;
  std::chrono::steady_clock::time_point deadline_;
};

}  // namespace

int launch_local_workers(const LocalLaunch& launch) {
  CRAFT_DEMAND(launch.nproc >= 1 && !launch.argv.empty(), "launch_local_workers: no workers");
  g_signal = 0;
  struct sigaction action {};
  action.sa_handler = note_signal;
  sigemptyset(&action.sa_mask);
  struct sigaction previous[3];
  const int signals[3] = {SIGINT, SIGTERM, SIGHUP};
  for (int i = 0; i < 3; ++i) ::sigaction(signals[i], &action, &previous[i]);
  Workers workers(launch);
  int result = 1;
  try {
    workers.start();
    result = workers.wait();
  } catch (...) {
    for (int i = 0; i < 3; ++i) ::sigaction(signals[i], &previous[i], nullptr);
    throw;
  }
  for (int i = 0; i < 3; ++i) ::sigaction(signals[i], &previous[i], nullptr);
  return result;
}

}  // namespace craft::distributed
