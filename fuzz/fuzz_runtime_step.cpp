// Runtime::step on a real small bundle (the fuzz_bundle seed, loaded once) with observations
// built from the input: missing or null arrays, NaN/Inf and huge values at chosen places,
// negative or zero sample counts, clocks that jump, wrongly sized results. Each input is one
// episode from reset(). Whatever comes in, step() must return, and an accepted step must
// command finite joint targets with a valid mode and affordance.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "craft/runtime.h"
#include "fuzz_util.h"

#ifndef CRAFT_FUZZ_BUNDLE_SEED
#error "CRAFT_FUZZ_BUNDLE_SEED: the packed bundle this harness steps (fuzz/CMakeLists.txt)"
#endif

namespace craft::fuzz {
namespace {

runtime::Runtime& loaded_runtime() {
  static std::unique_ptr<runtime::Runtime> rt = [] {
    const std::string packed = read_whole_file(CRAFT_FUZZ_BUNDLE_SEED);
    const std::string dir = scratch_dir() + "/step_bundle";
    write_bundle(unpack_bundle(reinterpret_cast<const uint8_t*>(packed.data()), packed.size()),
                 dir);
    runtime::RuntimeOptions options;
    options.tune_allocator = false;
    options.deadline_ms = 1e9;
    std::unique_ptr<runtime::Runtime> out;
    const runtime::Status status = runtime::Runtime::load(dir, options, &out);
    if (!status.ok()) {
      throw std::runtime_error("fuzz_runtime_step: the seed bundle does not load (" +
                               status.message + "); remake it with scripts/fuzz_corpus.py");
    }
    return out;
  }();
  return *rt;
}

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_runtime_step: %s\n", what);
  std::abort();
}

/// Up to three values of `values` replaced by raw bit patterns from the input.
void inject(ByteReader& in, std::vector<float>& values) {
  const int count = in.u8() % 4;
  for (int i = 0; i < count; ++i) {
    const size_t at = in.u8() % values.size();
    values[at] = in.raw<float>();
  }
}

/// The samples a step claims: mostly 0..40, sometimes negative or absurd.
int64_t sample_count(uint8_t code) {
  const auto c = static_cast<int8_t>(code);
  if (c == std::numeric_limits<int8_t>::min()) return std::numeric_limits<int64_t>::min();
  if (c < 0) return c;
  return c % 41;
}

struct Episode {
  std::vector<float> qpos, qvel, nominal, tactile;
  std::vector<uint8_t> pixels = std::vector<uint8_t>(4 * 4 * 3, 128);
  double time_s = 0.0;
  int64_t step = 0;
};

void check(const runtime::StepResult& r) {
  for (const float a : r.action) {
    if (!std::isfinite(a)) fail("an accepted step commanded a non-finite action");
  }
  if (r.z < 0 || r.z > 2) fail("z out of range");
  if (static_cast<int>(r.mode) > 2) fail("mode out of range");
}

/// One step: a control byte, a tactile byte, a byte of extras, then injections.
void fuzz_step(runtime::Runtime& rt, ByteReader& in, Episode& e) {
  const uint8_t control = in.u8(), tactile_code = in.u8(), extra = in.u8();
  const int64_t dim = rt.info().action_dim;
  for (int64_t i = 0; i < dim; ++i) {
    e.qpos[static_cast<size_t>(i)] = 0.1f * std::sin(0.1f * static_cast<float>(e.step + i));
  }
  e.qvel.assign(e.qvel.size(), 0.0f);
  e.nominal = e.qpos;
  const int64_t samples = sample_count(tactile_code);
  const double tone_hz = 10.0 + 2.0 * (extra >> 3);  // the input steers the estimator
  for (size_t s = 0; s < e.tactile.size(); ++s) {
    e.tactile[s] =
        50.0f + 3.0f * static_cast<float>(std::sin(tone_hz * 0.001 * (e.step * 20 + s / 10)));
  }
  if (control & 0x40) inject(in, e.qpos);
  if (control & 0x80) inject(in, e.tactile);
  if (extra & 0x04) inject(in, e.nominal);
  e.time_s = (extra & 0x02) ? in.raw<double>() : e.time_s + 0.02;

  // With images: a good frame and a broken one (no pixels, a negative or absurd size).
  runtime::CameraImage images[2];
  int64_t num_images = 0;
  if (control & 0x20) {
    num_images = static_cast<int8_t>(in.u8()) % 3;
    images[0] = {e.pixels.data(), 4, 4};
    images[1] = {nullptr, -static_cast<int64_t>(in.u8()), 1 << 20};
  }
  runtime::Observation obs;
  obs.time_s = e.time_s;
  obs.qpos = (control & 0x01) ? nullptr : e.qpos.data();
  obs.qvel = (control & 0x02) ? e.qvel.data() : nullptr;
  obs.nominal_action = (control & 0x04) ? e.nominal.data() : nullptr;
  obs.torque_reset = (control & 0x08) != 0;
  // Only a count the buffer holds comes with a pointer: a larger one would be the caller's bug.
  const bool null_tactile = (extra & 0x01) || samples > 40;
  obs.tactile = null_tactile ? nullptr : e.tactile.data();
  obs.tactile_samples = samples;
  obs.images = (control & 0x20) ? images : nullptr;
  obs.num_images = num_images;

  runtime::StepResult result = rt.make_result();
  if (control & 0x10) {
    runtime::StepResult wrong;  // not from make_result(): refused
    if (rt.step(obs, (extra & 0x80) ? nullptr : &wrong).ok()) fail("a bad result was accepted");
    return;
  }
  if (rt.step(obs, &result).ok()) check(result);
  ++e.step;
}

}  // namespace

int fuzz_runtime_step(const uint8_t* data, size_t size) {
  runtime::Runtime& rt = loaded_runtime();
  if (!rt.reset().ok()) fail("reset() failed");
  const auto dim = static_cast<size_t>(rt.info().action_dim);
  Episode e;
  e.qpos.resize(dim);
  e.qvel.resize(dim);
  e.tactile.resize(40 * 10);
  ByteReader in(data, size);
  // Enough steps to fill the estimator's history several times over, few enough to be fast.
  for (int t = 0; t < 120 && in.left() > 0; ++t) fuzz_step(rt, in, e);
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_runtime_step)
