#pragma once
// Contact onset in a tactile stream: the first moment the skin's level leaves its own start.
// For labels made from an episode's outcome (datasets/labels.h), where nobody marked when the
// contact began.
//
// Each channel c is compared with its own start: its baseline b_c is the median of its samples
// over the first baseline_s, its noise sigma_c is 1.4826 x their median absolute deviation. The
// deviation |x_c(n) - b_c| must exceed the channel's threshold
//     level                                                 when level > 0 (the stream's units)
//     max(sigmas * sigma_c, min_fraction * max_n |x_c(n) - b_c|)   otherwise
// for hold_s without a break (2 samples at least). The fraction of the channel's own range keeps
// a quiet or quantised start (sigma_c = 0) from firing on its first wiggle. The onset is the
// first sample of the first such run after the baseline, over all channels.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::signals {

/// The channels compared with their start: per taxel the field magnitude (of a 1-axis skin, its
/// value), or every axis of every taxel on its own.
enum class OnsetChannels { kMagnitude, kAxes };
constexpr std::array<EnumName<OnsetChannels>, 2> enum_names(OnsetChannels) {
  return {{{OnsetChannels::kMagnitude, "magnitude"}, {OnsetChannels::kAxes, "axes"}}};
}

struct OnsetConfig {
  OnsetChannels channels = OnsetChannels::kMagnitude;
  double baseline_s = 0.1;     ///< the start the level is compared with (3 samples at least)
  double sigmas = 8.0;         ///< threshold in the start's noise
  double min_fraction = 0.03;  ///< threshold floor: this share of the channel's largest deviation
  double level = 0.0;          ///< a fixed threshold in the stream's units; 0 = the two above
  double hold_s = 0.02;        ///< how long the level must stay past the threshold
  template <class V>
  void fields(V& v) {
    v("channels", channels);
    v("baseline_s", baseline_s);
    v("sigmas", sigmas);
    v("min_fraction", min_fraction);
    v("level", level);
    v("hold_s", hold_s);
  }
  /// Error naming `source` and the field for a value out of range.
  void validate(const std::string& source = "onset") const;
  /// "magnitude over max(8 sigma, 3 % of its range) for 0.02 s against the first 0.1 s".
  std::string text() const;
};

struct Onset {
  int64_t sample = -1;     ///< the first sample past the threshold; -1: none found
  int64_t channel = -1;    ///< the channel that crossed first
  double threshold = 0.0;  ///< that channel's threshold (the stream's units)
  double baseline = 0.0;   ///< that channel's baseline
};

/// The onset in `values` [N, C] (row-major, C channels) sampled at about `rate_hz` (for the
/// sample counts of baseline_s and hold_s). No onset when N is too short for the baseline.
Onset detect_onset(const std::vector<float>& values, int64_t channels, double rate_hz,
                   const OnsetConfig& config);

}  // namespace craft::signals
