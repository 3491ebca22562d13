// The contact-onset detector (signals/onset.h) on signals whose onset is known by construction.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "signals/onset.h"
#include "test_util.h"

namespace craft::signals {
namespace {

/// One channel at 100 Hz: `start` plus Gaussian noise of `sigma` until `onset`, then `start +
/// step` (with the same noise).
std::vector<float> step_signal(int64_t n, int64_t onset, double start, double step, double sigma,
                               uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<float> x;
  for (int64_t i = 0; i < n; ++i) {
    x.push_back(static_cast<float>(start + (i >= onset ? step : 0.0) + noise(rng)));
  }
  return x;
}

TEST(Onset, FindsANoisyStepAtItsFirstSample) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const auto x = step_signal(300, 137, 5.0, 4.0, 0.1, seed);
    OnsetConfig config;
    config.baseline_s = 0.6;  // 60 samples: a steady noise estimate
    const Onset onset = detect_onset(x, 1, 100.0, config);
    EXPECT_EQ(onset.sample, 137) << "seed " << seed;
    EXPECT_EQ(onset.channel, 0);
    EXPECT_NEAR(onset.baseline, 5.0, 0.1);
    EXPECT_NEAR(onset.threshold, 0.8, 0.45) << "seed " << seed;  // 8 sigma of 0.1
  }
}

TEST(Onset, AQuantisedStartIsHeldByTheRangeFloor) {
  // Constant start (sigma 0), then a ramp of 0.05, 0.15, ... 9.95 above it: 3 % of that range
  // is 0.2985, first passed by 0.35.
  std::vector<float> x(100, 2.0f);
  for (int i = 0; i < 100; ++i) x.push_back(2.0f + 0.1f * (static_cast<float>(i) + 0.5f));
  const Onset onset = detect_onset(x, 1, 100.0, OnsetConfig{});
  EXPECT_EQ(onset.sample, 100 + 3);
  EXPECT_NEAR(onset.threshold, 0.2985, 1e-5);
}

TEST(Onset, AFixedLevelAndTheHoldTime) {
  std::vector<float> x(50, 1.0f);
  x[20] = 9.0f;  // one spike: shorter than the hold
  for (int i = 0; i < 50; ++i) x.push_back(1.025f + 0.05f * static_cast<float>(i));
  OnsetConfig config;
  config.level = 1.0;
  config.hold_s = 0.05;  // 5 samples at 100 Hz
  const Onset onset = detect_onset(x, 1, 100.0, config);
  EXPECT_EQ(onset.sample, 50 + 20);  // 0.025 + 0.05 * 20 = 1.025 > 1
  EXPECT_DOUBLE_EQ(onset.threshold, 1.0);
}

TEST(Onset, TheEarliestChannelWins) {
  // Two interleaved channels [N, 2]: channel 1 leaves its start 10 samples before channel 0.
  const auto a = step_signal(200, 120, 0.0, 5.0, 0.1, 3);
  const auto b = step_signal(200, 110, 40.0, -5.0, 0.1, 4);
  std::vector<float> x;
  for (size_t i = 0; i < a.size(); ++i) {
    x.push_back(a[i]);
    x.push_back(b[i]);
  }
  const Onset onset = detect_onset(x, 2, 100.0, OnsetConfig{});
  EXPECT_EQ(onset.sample, 110);
  EXPECT_EQ(onset.channel, 1);
  EXPECT_NEAR(onset.baseline, 40.0, 0.1);
}

TEST(Onset, NoneInAFlatOrShortStream) {
  EXPECT_EQ(detect_onset(step_signal(300, 1000, 5.0, 0.0, 0.1), 1, 100.0, {}).sample, -1);
  EXPECT_EQ(detect_onset(std::vector<float>(300, 3.0f), 1, 100.0, {}).sample, -1);
  EXPECT_EQ(detect_onset({1.0f, 2.0f, 3.0f}, 1, 100.0, {}).sample, -1);
  EXPECT_EQ(detect_onset({}, 0, 100.0, {}).sample, -1);
}

TEST(Onset, ConfigValuesOutOfRangeNameTheField) {
  OnsetConfig config;
  config.baseline_s = 0.0;
  test::expect_error([&] { config.validate("craft label"); }, {"craft label", "baseline_s", "> 0"});
  config = {};
  config.min_fraction = 1.5;
  test::expect_error([&] { config.validate(); }, {"min_fraction", "[0, 1)", "1.5"});
  config = {};
  config.sigmas = 0.0;
  config.min_fraction = 0.0;
  test::expect_error([&] { config.validate(); }, {"level", "sigmas and min_fraction"});
  EXPECT_EQ(OnsetConfig{}.text(),
            "magnitude over max(8 sigma, 3% of its range) for 0.02 s against the first 0.1 s");
}

}  // namespace
}  // namespace craft::signals
