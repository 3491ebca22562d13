#pragma once
// Stopping long work cleanly on SIGINT (Ctrl-C) and SIGTERM (a scheduler's stop): the signal is
// recorded, and the work stops at its next clean point (training: after the current step, with
// last.pt saved) and says how to continue. Another signal, a second or more later, ends the process
// at once.

#include <string>

#include "core/error.h"

namespace craft {

/// Installs handlers for SIGINT and SIGTERM that record the first signal (and print one line
/// saying the work will stop at its next clean point); another one a second or more later ends
/// the process at once with exit status 128 + signal. Sooner, it is the same stop (`timeout`
/// signals the process and then its group; a terminal, every process of the job). `announce`:
/// print that line (one rank of several does). Idempotent.
void install_stop_handlers(bool announce = true);

/// The signal that asked the work to stop (SIGINT, SIGTERM), 0 while none has.
int stop_signal();

/// Test and library use: forget a recorded signal.
void clear_stop_signal();

/// "SIGINT", "SIGTERM", or "signal N".
std::string signal_name(int signal);

/// Work stopped by a signal before it had anything to keep (a run before its first step):
/// "interrupted by SIGINT <what>".
class InterruptedError : public Error {
 public:
  InterruptedError(int signal, const std::string& what)
      : Error("interrupted by " + signal_name(signal) + " " + what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

}  // namespace craft
