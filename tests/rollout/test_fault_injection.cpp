// The injected sensor faults (rollout/fault_injection.h) on field-vector samples: what reaches
// the runtime changes only on the faulty pad, over all of its taxels and axes.

#include <gtest/gtest.h>

#include <vector>

#include "core/error.h"
#include "rollout/fault_injection.h"

namespace craft::rollout {
namespace {

constexpr int64_t kSensors = 2, kValuesPerSensor = 5 * 3;  // 2 pads x 5 taxels x 3 axes

/// n samples whose every value is distinct: base + 100 * sample + value index.
std::vector<float> samples(int64_t n, float base) {
  std::vector<float> out;
  for (int64_t i = 0; i < n * kSensors * kValuesPerSensor; ++i) {
    out.push_back(base + static_cast<float>(100 * (i / (kSensors * kValuesPerSensor)) +
                                            i % (kSensors * kValuesPerSensor)));
  }
  return out;
}

runtime::Observation observation(const std::vector<float>& tactile, int64_t n) {
  runtime::Observation in;
  in.tactile = tactile.data();
  in.tactile_samples = n;
  return in;
}

TEST(FaultInjection, FreezesAndSaturatesEveryAxisOfTheFaultyPadOnly) {
  FaultOptions frozen;
  frozen.kind = FaultKind::kFrozen;
  frozen.at_s = 1.0;
  frozen.sensor = 1;
  FaultInjector injector(frozen, kSensors, kValuesPerSensor);
  const std::vector<float> before = samples(2, 0.0f);
  runtime::Observation in = observation(before, 2);
  EXPECT_FALSE(injector.apply(0.5, in));
  const std::vector<float> after = samples(3, 1000.0f);
  in = observation(after, 3);
  EXPECT_TRUE(injector.apply(1.0, in));
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t v = 0; v < kSensors * kValuesPerSensor; ++v) {
      const size_t at = static_cast<size_t>(i * kSensors * kValuesPerSensor + v);
      // Pad 1 repeats its last reading before the onset (sample 1 of `before`); pad 0 is live.
      const float expected = v < kValuesPerSensor
                                 ? after[at]
                                 : before[static_cast<size_t>(kSensors * kValuesPerSensor + v)];
      EXPECT_EQ(in.tactile[at], expected) << "sample " << i << ", value " << v;
    }
  }

  FaultOptions saturated = frozen;
  saturated.kind = FaultKind::kSaturated;
  saturated.sensor = 0;
  saturated.full_scale_ut = 5000.0;
  FaultInjector saturate(saturated, kSensors, kValuesPerSensor);
  in = observation(after, 3);
  EXPECT_TRUE(saturate.apply(2.0, in));
  for (int64_t v = 0; v < kSensors * kValuesPerSensor; ++v) {
    EXPECT_EQ(in.tactile[v], v < kValuesPerSensor ? 5000.0f : after[static_cast<size_t>(v)]) << v;
  }
}

TEST(FaultInjection, AFaultOnAPadThePlantLacksIsAnOptionError) {
  FaultOptions frozen;
  frozen.kind = FaultKind::kFrozen;
  frozen.sensor = 1;
  EXPECT_THROW(FaultInjector(frozen, 1, 15), OptionError);
  frozen.sensor = -1;
  EXPECT_THROW(FaultInjector(frozen, 2, 15), OptionError);
}

}  // namespace
}  // namespace craft::rollout
