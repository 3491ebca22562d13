#include "recorder/stream_clock.h"

#include <algorithm>
#include <cmath>

#include "core/text.h"

namespace craft::recorder {

namespace {

constexpr double kSmallestInterval_s = 1e-6;
const double kBinRatio = std::log(1.01);

int bin_of(double interval_s, int bins) {
  const double x = std::log(std::max(interval_s, kSmallestInterval_s) / kSmallestInterval_s);
  return std::min(static_cast<int>(x / kBinRatio), bins - 1);
}

}  // namespace

bool StreamClock::accept(double time_s) {
  if (!std::isfinite(time_s) || (samples_ > 0 && !(time_s > last_s_))) {
    ++refused_;
    return false;
  }
  if (samples_ == 0) {
    first_s_ = time_s;
  } else {
    const double gap_s = time_s - last_s_;
    largest_gap_s_ = std::max(largest_gap_s_, gap_s);
    if (gap_s > jump_s_) ++jumps_;
    ++interval_bins_[static_cast<size_t>(bin_of(gap_s, kBins))];
  }
  last_s_ = time_s;
  ++samples_;
  return true;
}

std::string StreamClock::refusal(double time_s) const {
  if (!std::isfinite(time_s)) return name_ + ": time " + number_text(time_s) + " is not finite";
  return name_ + ": time " + number_text(time_s) + " s is not after the stream's last sample at " +
         number_text(last_s_) + " s";
}

double StreamClock::median_rate_hz() const {
  if (samples_ < 2) return 0.0;
  // The upper median, as the episode format's rate check takes it.
  const int64_t half = (samples_ - 1) / 2 + 1;
  int64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += interval_bins_[static_cast<size_t>(b)];
    if (seen >= half) return 1.0 / (kSmallestInterval_s * std::exp((b + 0.5) * kBinRatio));
  }
  return 0.0;
}

}  // namespace craft::recorder
