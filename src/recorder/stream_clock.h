#pragma once
// One recorded stream's clock: refuses a time at or before its last one, counts the gaps longer
// than the jump limit, and keeps a histogram of its intervals for the median rate at close (the
// episode format's rate check) without holding the stream's times.

#include <array>
#include <cstdint>
#include <string>
#include <utility>

namespace craft::recorder {

class StreamClock {
 public:
  StreamClock(std::string name, double jump_s) : name_(std::move(name)), jump_s_(jump_s) {}

  /// Whether `time_s` may follow the stream's last sample (finite and later); counts it if so.
  bool accept(double time_s);
  /// "<name>: time <t> s is not after the stream's last sample at <last> s".
  std::string refusal(double time_s) const;

  const std::string& name() const { return name_; }
  int64_t samples() const { return samples_; }
  int64_t refused() const { return refused_; }
  int64_t jumps() const { return jumps_; }
  double first_s() const { return first_s_; }
  double last_s() const { return last_s_; }
  double largest_gap_s() const { return largest_gap_s_; }
  /// The rate of the intervals' (upper) median so far, within 1 %; 0 with fewer than 2
  /// samples.
  double median_rate_hz() const;

 private:
  static constexpr int kBins = 2400;  ///< 1 % bins from 1 µs up
  std::string name_;
  double jump_s_;
  int64_t samples_ = 0;
  int64_t refused_ = 0;
  int64_t jumps_ = 0;
  double first_s_ = 0.0;
  double last_s_ = 0.0;
  double largest_gap_s_ = 0.0;
  std::array<int64_t, kBins> interval_bins_{};
};

}  // namespace craft::recorder
