#include "core/interrupt.h"

#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstring>

namespace craft {

namespace {

std::atomic<int> g_stop_signal{0};
std::atomic<int64_t> g_first_signal_ns{0};
std::atomic<bool> g_announce{true};

/// CLOCK_MONOTONIC in nanoseconds (clock_gettime is async-signal-safe).
int64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

void on_stop_signal(int signal) {
  int none = 0;
  if (!g_stop_signal.compare_exchange_strong(none, signal)) {
    constexpr int64_t kSameStop_ns = 1000000000;  // one stop, delivered twice
    if (monotonic_ns() - g_first_signal_ns.load() >= kSameStop_ns) _exit(128 + signal);
    return;
  }
  g_first_signal_ns.store(monotonic_ns());
  static const char message[] =
      "\ncraft: stopping at the next clean point (in training: after this step, with last.pt "
      "saved); another signal stops at once\n";
  if (!g_announce.load()) return;
  // write(2) is async-signal-safe; stdio is not.
  [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, message, sizeof message - 1);
}

}  // namespace

void install_stop_handlers(bool announce) {
  g_announce.store(announce);
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = on_stop_signal;
  action.sa_flags = SA_RESTART;  // the work goes on until its clean point: no EINTR midway
  sigemptyset(&action.sa_mask);  // one handler at a time: the first signal's time is set
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  for (const int signal : {SIGINT, SIGTERM}) sigaction(signal, &action, nullptr);
}

int stop_signal() {
  return g_stop_signal.load();
}

void clear_stop_signal() {
  g_stop_signal.store(0);
}

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

}  // namespace craft
