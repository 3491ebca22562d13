// The robot runtime's step() on one thread, on a bundle given by CRAFT_BENCH_BUNDLE (make one
// with `craft demo` or `craft export`): 20 new tactile samples per 50 Hz step, external policy.
// The mean hides the frame-completing steps; craft_runtime_replay prints p50/p99 per step.
// BM_SensorHealthUpdate times the sensor-health part of a step alone.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include "craft/runtime.h"
#include "runtime/sensor_health.h"

namespace {

void BM_RuntimeStep(benchmark::State& state) {
  const char* bundle = std::getenv("CRAFT_BENCH_BUNDLE");
  if (!bundle) {
    state.SkipWithError("set CRAFT_BENCH_BUNDLE to a bundle folder (craft export)");
    return;
  }
  std::unique_ptr<craft::runtime::Runtime> rt;
  const craft::runtime::Status status = craft::runtime::Runtime::load(bundle, {}, &rt);
  if (!status.ok()) {
    state.SkipWithError(status.message.c_str());
    return;
  }
  const auto dim = static_cast<size_t>(rt->info().action_dim);
  // 10 s of noise, cycled, so that the timed loop does nothing but step().
  constexpr int64_t kSteps = 500;
  std::vector<float> qpos(dim, 0.1f), nominal(dim, 0.1f), tactile(kSteps * 20 * 10);
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(50.0f, 1.0f);
  for (auto& v : tactile) v = noise(rng);
  craft::runtime::StepResult result = rt->make_result();
  craft::runtime::Observation obs;
  obs.qpos = qpos.data();
  obs.nominal_action = nominal.data();
  obs.tactile_samples = 20;
  int64_t step = 0;
  for (auto _ : state) {
    obs.tactile = tactile.data() + (step % kSteps) * 200;
    obs.time_s = static_cast<double>(++step) / 50.0;
    benchmark::DoNotOptimize(rt->step(obs, &result));
  }
}
BENCHMARK(BM_RuntimeStep)->Unit(benchmark::kMicrosecond);

// The sensor-health checks alone, part of every step(): 20 samples of 10 channels.
void BM_SensorHealthUpdate(benchmark::State& state) {
  constexpr int64_t kSteps = 500;
  craft::runtime::SensorHealthMonitor monitor({}, 10, 1000.0);
  std::vector<float> tactile(kSteps * 20 * 10);
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(50.0f, 1.0f);
  for (auto& v : tactile) v = noise(rng);
  std::vector<uint8_t> health(10);
  int64_t step = 0;
  for (auto _ : state) {
    const float* samples = tactile.data() + (step % kSteps) * 200;
    benchmark::DoNotOptimize(
        monitor.update(static_cast<double>(++step) / 50.0, samples, 20, health.data()));
  }
}
BENCHMARK(BM_SensorHealthUpdate)->Unit(benchmark::kMicrosecond);

}  // namespace
