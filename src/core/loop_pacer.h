#pragma once
// Paces a loop at a fixed rate on the wall clock, as a robot's control loop is paced, so that
// work beside the loop (the policy's chunk prefetch) gets the time it would get on the robot.

#include <algorithm>
#include <chrono>
#include <thread>

namespace craft {

class LoopPacer {
 public:
  explicit LoopPacer(double rate_hz)
      : period_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / rate_hz))),
        next_tick_(Clock::now()) {}

  /// Sleeps until one period after the last tick. A tick missed by an overrun starts at once,
  /// and the ticks after it count from there: late steps are not run back to back.
  void wait() {
    next_tick_ = std::max(next_tick_ + period_, Clock::now());
    std::this_thread::sleep_until(next_tick_);
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::duration period_;
  Clock::time_point next_tick_;
};

}  // namespace craft
