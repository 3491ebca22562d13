#pragma once
// `craft train --nproc N`: starts N copies of this program on this machine as ranks 0..N-1
// of one world (torchrun's variables, a free loopback port), and waits. When a rank fails the
// others get `grace_s` to end on their own (their collectives fail on the lost peer), then
// are stopped. SIGINT, SIGTERM and SIGHUP to the launcher (a cancelled job) are passed on to
// the workers. No torch here.

#include <string>
#include <vector>

namespace craft::distributed {

struct LocalLaunch {
  std::vector<std::string> argv;  ///< the worker's command line, argv[0] the program
  int nproc = 1;
  double grace_s = 120.0;
  /// CRAFT_NUM_THREADS for each worker when > 0 (and the variable is not set already).
  int threads_per_worker = 0;
};

/// Runs the workers; returns 0 when every rank succeeded, else the first failed rank's exit
/// status (1 when it was killed). Prints one line to stderr per failed rank, naming it.
int launch_local_workers(const LocalLaunch& launch);

}  // namespace craft::distributed
