#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "core/loop_pacer.h"

namespace craft {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

TEST(LoopPacer, EachWaitEndsOnePeriodAfterTheLastTick) {
  LoopPacer pacer(200.0);  // 5 ms
  const auto start = Clock::now();
  for (int i = 0; i < 6; ++i) pacer.wait();
  EXPECT_GE(ms_since(start), 30.0);
}

// After an overrun the missed tick starts at once, and the next one is a whole period later:
// the late steps are not run back to back to catch up (which would return at once).
TEST(LoopPacer, AnOverrunIsNotMadeUp) {
  LoopPacer pacer(50.0);  // 20 ms
  pacer.wait();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // five periods late
  pacer.wait();
  const auto late_tick = Clock::now();
  pacer.wait();
  EXPECT_GE(ms_since(late_tick), 10.0);
}

}  // namespace
}  // namespace craft
