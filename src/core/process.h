#pragma once
// Runs a helper program (the ONNX exporter's Python, node) without a shell, with a time limit.

#include <string>
#include <vector>

namespace craft {

struct ProcessResult {
  int exit_code = -1;  ///< the program's exit status; -1 when a signal ended it
  int signal = 0;      ///< the signal that ended it (SIGKILL after a timeout), else 0
  bool timed_out = false;
  std::string output;  ///< stdout and stderr together, as the program wrote them
};

/// Runs argv[0] (looked up on PATH) with `argv` and stdin from /dev/null, in a process group of
/// its own; after `timeout_s` the whole group is killed. Error naming the program when it
/// cannot be started or waited for.
ProcessResult run_process(const std::vector<std::string>& argv, double timeout_s);

}  // namespace craft
