// Benchmarks of src/sim (Google Benchmark): the simulator with the scripted expert, per control
// step, with and without the three 120x160 cameras. The counter "realtime_x" is simulated time
// per wall time (docs/benchmarks.md, "Simulator"). For a per-core figure, run with
// LP_NUM_THREADS=1 so that llvmpipe renders on one thread.

#include <benchmark/benchmark.h>

#include "sim/generate.h"
#include "sim/scripted_expert.h"
#include "sim/unscrew_sim.h"

namespace craft::sim {
namespace {

/// One scripted episode of 15 s per iteration; arg 0: no images, 1: three cameras.
void BM_SimScriptedEpisode(benchmark::State& state) {
  SimConfig config;
  config.render = state.range(0) != 0;
  UnscrewSim sim(config);
  uint64_t index = 0;
  double simulated_s = 0.0;
  for (auto _ : state) {
    const TorqueCondition condition =
        index % 2 == 0 ? TorqueCondition::kSufficient : TorqueCondition::kInsufficient;
    const ScriptedEpisodeRecord rec =
        run_scripted_episode(sim, derive_seed(1, index++), condition, nullptr);
    simulated_s += rec.duration_s;
    benchmark::DoNotOptimize(rec.success);
  }
  state.counters["realtime_x"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimScriptedEpisode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// One control step (20 physics steps, tactile, and the cameras when arg 1) with a fixed action.
void BM_SimStep(benchmark::State& state) {
  SimConfig config;
  config.render = state.range(0) != 0;
  UnscrewSim sim(config);
  sim.reset(3, TorqueCondition::kSufficient);
  const Action action = sim.home_action();
  for (auto _ : state) benchmark::DoNotOptimize(sim.step(action).t_s);
  state.counters["realtime_x"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / config.control_rate_hz,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace craft::sim
