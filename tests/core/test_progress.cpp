#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "core/progress.h"

namespace craft {
namespace {

// A resumed training run starts its bar at the checkpoint's step. Counting those steps in the
// rate made a resumed run's ETA several times too short.
TEST(Progress, RateExcludesTheUnitsDoneBeforeStartAt) {
  Progress progress("train", 100, "step", /*enabled=*/false);
  progress.start_at(50);
  progress.update(60);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // Bracketed by two clock reads, the rate of the 10 new units is exact whatever the load; all
  // 60 units would be 6 times too fast.
  const double before_s = progress.elapsed_s();
  const double rate = progress.rate_per_s();
  const double after_s = progress.elapsed_s();
  EXPECT_GE(rate, 10.0 / after_s);
  EXPECT_LE(rate, 10.0 / before_s);
}

TEST(Progress, UnitsBelowStartAtGiveNoNegativeRate) {
  Progress progress("train", 100, "step", /*enabled=*/false);
  progress.start_at(50);
  progress.update(40);
  EXPECT_EQ(progress.rate_per_s(), 0.0);
}

TEST(Progress, StartAtIsClampedToTheTotal) {
  Progress progress("train", 10, "step", /*enabled=*/false);
  progress.start_at(25);
  progress.update(10);
  EXPECT_EQ(progress.rate_per_s(), 0.0);
}

TEST(Progress, SlowRatesReadAsTimePerUnit) {
  EXPECT_EQ(format_rate(12.34, "step"), "12.3 step/s");
  EXPECT_EQ(format_rate(1.0, "step"), "1.0 step/s");
  EXPECT_EQ(format_rate(0.04, "rollout"), "25.0 s/rollout");
  EXPECT_EQ(format_rate(0.0, "rollout"), "0.0 rollout/s");
}

}  // namespace
}  // namespace craft
