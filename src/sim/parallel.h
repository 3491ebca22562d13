#pragma once
// Runs simulator jobs on worker threads, each thread with its own UnscrewSim (MuJoCo data and
// the EGL context are per thread). Used by generation and by open- and closed-loop rollouts.

#include <cstdint>
#include <functional>
#include <string>

#include "core/progress.h"
#include "sim/sim_config.h"
#include "sim/unscrew_sim.h"

namespace craft::sim {

/// job(sim, worker, index) for index in [0, count); job i goes to whichever worker is free, so
/// a job's result must depend only on its index. The first exception stops the others and is
/// rethrown here.
using SimJob = std::function<void(UnscrewSim& sim, int worker, int64_t index)>;
void run_parallel(const SimConfig& config, int64_t count, int workers, Progress& progress,
                  const SimJob& job);

/// The worker count run_parallel uses for `workers` and `count`.
int parallel_workers(int workers, int64_t count);

}  // namespace craft::sim
