// The tactile sensor-health monitor on streams made here: a noisy live skin stays healthy; a
// frozen, saturated or missing channel and a bad clock are each flagged after exactly the
// configured time, on the channels they hit; the config refuses nonsense, naming the key.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "craft/runtime.h"
#include "runtime/sensor_health.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

constexpr int64_t kChannels = 10;
constexpr double kRateHz = 1000.0;
constexpr int64_t kPerStep = 20;  ///< samples per 50 Hz control step

/// A live skin: baseline plus white noise of 0.6 µT RMS, quantised to 0.15 µT (the simulator's
/// and an MLX90393's figures).
class Skin {
 public:
  explicit Skin(uint32_t seed) : rng_(seed) {}
  std::vector<float> packet(int64_t n) {
    std::vector<float> out(static_cast<size_t>(n * kChannels));
    for (int64_t i = 0; i < n; ++i) {
      for (int64_t c = 0; c < kChannels; ++c) {
        const double v = 50.0 + 5.0 * static_cast<double>(c) + noise_(rng_);
        out[static_cast<size_t>(i * kChannels + c)] =
            static_cast<float>(0.15 * std::round(v / 0.15));
      }
    }
    return out;
  }

 private:
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 0.6};
};

struct Step {
  uint32_t flags = 0;
  std::vector<uint8_t> health = std::vector<uint8_t>(kChannels, 0);
};

Step update(SensorHealthMonitor& monitor, double t_s, const std::vector<float>& samples) {
  Step s;
  const auto n = static_cast<int64_t>(samples.size()) / kChannels;
  s.flags = monitor.update(t_s, samples.data(), n, s.health.data());
  return s;
}

TEST(SensorHealth, LiveNoisySkinStaysHealthyAndUnsuspected) {
  SensorHealthMonitor monitor(SensorHealthConfig{}, kChannels, kRateHz);
  Skin skin(1);
  int64_t suspect_steps = 0;
  for (int k = 0; k < 3000; ++k) {  // a minute of control steps
    const Step s = update(monitor, 0.02 * (k + 1), skin.packet(kPerStep));
    ASSERT_EQ(s.flags, 0u) << "step " << k;
    suspect_steps += monitor.suspect() ? 1 : 0;
  }
  EXPECT_EQ(suspect_steps, 0);
}

TEST(SensorHealth, FrozenChannelIsFlaggedAfterFrozenAfterS) {
  SensorHealthMonitor monitor(SensorHealthConfig{}, kChannels, kRateHz);
  Skin skin(2);
  for (int k = 0; k < 50; ++k) update(monitor, 0.02 * (k + 1), skin.packet(kPerStep));
  // Channel 7 (sensor 1, magnetometer 2) repeats its reading from here on.
  float held = 0.0f;
  int64_t frozen_samples = 0;
  for (int k = 50; k < 60; ++k) {
    std::vector<float> p = skin.packet(kPerStep);
    for (int64_t i = 0; i < kPerStep; ++i) {
      if (k == 50 && i == 0) held = p[7];
      p[static_cast<size_t>(i * kChannels + 7)] = held;
    }
    frozen_samples += kPerStep;
    const Step s = update(monitor, 0.02 * (k + 1), p);
    EXPECT_TRUE(monitor.suspect()) << "19 repeats and more are past suspect_repeats";
    // 100 repeats after the first reading = frozen_after_s at 1 kHz.
    const bool expected = frozen_samples - 1 >= 100;
    EXPECT_EQ((s.flags & kSensorFrozen) != 0, expected) << "after " << frozen_samples;
    for (int64_t c = 0; c < kChannels; ++c) {
      EXPECT_EQ(s.health[static_cast<size_t>(c)], c == 7 && expected ? kChannelFrozen : 0) << c;
    }
  }
  // Live again: healthy at once.
  const Step s = update(monitor, 0.02 * 61, skin.packet(kPerStep));
  EXPECT_EQ(s.flags, 0u);
}

TEST(SensorHealth, SaturatedChannelIsFlaggedAtTheLimit) {
  SensorHealthConfig config;
  config.saturation_high_ut = 400.0;
  SensorHealthMonitor monitor(config, kChannels, kRateHz);
  Skin skin(3);
  update(monitor, 0.02, skin.packet(kPerStep));
  std::vector<float> p = skin.packet(kPerStep);
  // 19 samples at the limit on channel 2: suspect, not yet 20 ms of saturation.
  for (int64_t i = 1; i < kPerStep; ++i) p[static_cast<size_t>(i * kChannels + 2)] = 400.0f;
  Step s = update(monitor, 0.04, p);
  EXPECT_EQ(s.flags, 0u);
  EXPECT_TRUE(monitor.suspect());
  p = skin.packet(kPerStep);
  p[2] = 401.0f;  // the 20th in a row
  s = update(monitor, 0.06, p);
  EXPECT_EQ(s.flags, static_cast<uint32_t>(kSensorSaturated));
  EXPECT_EQ(s.health[2], kChannelSaturated);
  EXPECT_EQ(s.health[3], 0);
}

TEST(SensorHealth, MissingSamplesAreFlaggedAfterMissingAfterS) {
  SensorHealthMonitor monitor(SensorHealthConfig{}, kChannels, kRateHz);
  Skin skin(4);
  update(monitor, 0.02, skin.packet(kPerStep));
  const std::vector<float> none;
  // 0.04 .. 0.10: 80 ms without samples is a late packet; 100 ms is a missing sensor.
  for (int k = 2; k <= 5; ++k) EXPECT_EQ(update(monitor, 0.02 * k, none).flags, 0u) << k;
  const Step s = update(monitor, 0.12, none);
  EXPECT_EQ(s.flags, static_cast<uint32_t>(kSensorMissing));
  for (uint8_t h : s.health) EXPECT_EQ(h, kChannelMissing);
  EXPECT_EQ(update(monitor, 0.14, skin.packet(kPerStep)).flags, 0u);
}

TEST(SensorHealth, ClockGoingBackOrJumpingIsAFault) {
  SensorHealthMonitor monitor(SensorHealthConfig{}, kChannels, kRateHz);
  Skin skin(5);
  update(monitor, 1.00, skin.packet(kPerStep));
  EXPECT_EQ(update(monitor, 1.02, skin.packet(kPerStep)).flags, 0u);
  EXPECT_EQ(update(monitor, 1.01, skin.packet(kPerStep)).flags, uint32_t{kClockFault});
  EXPECT_EQ(update(monitor, 1.03, skin.packet(kPerStep)).flags, 0u);
  EXPECT_EQ(update(monitor, 1.30, skin.packet(kPerStep)).flags, uint32_t{kClockFault});
  EXPECT_EQ(update(monitor, NAN, skin.packet(kPerStep)).flags, uint32_t{kClockFault});
  // reset() forgets the clock: a new episode may start at 0.
  monitor.reset();
  EXPECT_EQ(update(monitor, 0.0, skin.packet(kPerStep)).flags, 0u);
}

TEST(SensorHealth, DisabledMonitorFlagsNothing) {
  SensorHealthConfig config;
  config.enabled = false;
  SensorHealthMonitor monitor(config, kChannels, kRateHz);
  const std::vector<float> constant(kPerStep * kChannels, 9999.0f);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(update(monitor, 0.5 - 0.02 * k, constant).flags, 0u);
    EXPECT_FALSE(monitor.suspect());
  }
}

TEST(SensorHealth, ConfigErrorsNameTheKey) {
  const auto parse = [](const char* text) {
    return parse_fields<SensorHealthConfig>(
        JsonFields(Json::parse(text), "sensor_health", "manifest.json"));
  };
  EXPECT_EQ(parse(R"({"on_fault": "stop"})").on_fault, FaultAction::kStop);
  test::expect_error([&] { parse(R"({"on_fault": "panic"})"); },
                     {"manifest.json", "on_fault", "\"hold\"", "\"panic\""});
  test::expect_error([&] { parse(R"({"frozen_after_s": 0})"); },
                     {"manifest.json", "sensor_health.frozen_after_s", "> 0"});
  test::expect_error([&] { parse(R"({"saturation_low_ut": 5, "saturation_high_ut": 1})"); },
                     {"sensor_health.saturation_low_ut", "below saturation_high_ut"});
  test::expect_error([&] { parse(R"({"suspect_repeats": 0})"); },
                     {"sensor_health.suspect_repeats", ">= 1"});
  test::expect_error([&] { parse(R"({"frozen_after": 1})"); }, {"frozen_after"});
}

}  // namespace
}  // namespace craft::runtime
