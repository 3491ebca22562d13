// A bundle folder (manifest.json, weights, configs, recovery) through Runtime::load, then a few
// steps of what loaded. The input is a packed folder (fuzz_util.h); half of the seeds ask the
// harness to recompute the manifest's checksums, so mutations reach the manifest's fields, the
// configs and the weight parser behind the sha256 check instead of stopping at it.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "craft/runtime.h"
#include "fuzz_util.h"

namespace craft::fuzz {
namespace {

/// Steps a loaded bundle with plausible input: what a bundle declares must not break step().
void step_loaded(runtime::Runtime& rt) {
  const runtime::RuntimeInfo& info = rt.info();
  std::vector<float> qpos(info.joint_names.size(), 0.1f);
  std::vector<float> nominal(static_cast<size_t>(info.action_dim), 0.1f);
  std::vector<float> tactile(static_cast<size_t>(20 * info.tactile_channels), 50.0f);
  runtime::StepResult result = rt.make_result();
  runtime::Observation obs;
  obs.qpos = qpos.empty() ? nullptr : qpos.data();
  obs.num_joints = static_cast<int64_t>(qpos.size());
  obs.nominal_action = nominal.data();
  obs.tactile = tactile.data();
  obs.tactile_samples = 20;
  for (int t = 0; t < 4; ++t) {
    obs.time_s = 0.02 * t;
    const runtime::Status status = rt.step(obs, &result);
    if (!status.ok()) continue;  // a refused step is reported, not a crash
    for (const float a : result.action) {
      if (!std::isfinite(a)) {
        std::fprintf(stderr, "fuzz_bundle: step() commanded a non-finite action\n");
        std::abort();
      }
    }
  }
}

}  // namespace

int fuzz_bundle(const uint8_t* data, size_t size) {
  const std::string dir = scratch_dir() + "/bundle";
  write_bundle(unpack_bundle(data, size), dir);
  runtime::RuntimeOptions options;
  options.tune_allocator = false;  // process-wide, and nothing to measure here
  options.deadline_ms = 1e9;
  std::unique_ptr<runtime::Runtime> rt;
  const runtime::Status status = runtime::Runtime::load(dir, options, &rt);
  if (status.ok() != (rt != nullptr)) {
    std::fprintf(stderr, "fuzz_bundle: load() returned %s with %s runtime\n",
                 status.ok() ? "ok" : status.message.c_str(), rt ? "a" : "no");
    std::abort();
  }
  if (rt) step_loaded(*rt);
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_bundle)
