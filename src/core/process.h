#pragma once
// Runs a helper program (the ONNX exporter's Python, node) without a shell, with a time limit.

#include <string>
#include <vector>

namespace craft {

struct ProcessResult {
  int exit_code = -1;  ///< the program's status; -1 when it was killed by a signal
  bool timed_out = false;
  std::string output;  ///< stdout and stderr together, as the program wrote them
};

/// Runs argv[0] (looked up on PATH) with `argv`, waits at most `timeout_s` and kills it after
/// that. Error naming the program when it cannot be started.
ProcessResult run_process(const std::vector<std::string>& argv, double timeout_s);

}  // namespace craft
