#include "signals/onset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/text.h"

namespace craft::signals {

namespace {

double median_of(std::vector<double> values) {
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    m = 0.5 *
        (m + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

/// A channel's start and how far it must leave it.
struct ChannelStart {
  double baseline = 0.0;
  double threshold = 0.0;
};

ChannelStart channel_start(const std::vector<float>& values, int64_t channels, int64_t c,
                           int64_t baseline_samples, const OnsetConfig& config) {
  const int64_t n = static_cast<int64_t>(values.size()) / channels;
  std::vector<double> start;
  for (int64_t i = 0; i < baseline_samples; ++i) start.push_back(values[i * channels + c]);
  ChannelStart s;
  s.baseline = median_of(start);
  if (config.level > 0.0) {
    s.threshold = config.level;
    return s;
  }
  for (double& v : start) v = std::fabs(v - s.baseline);
  const double sigma = 1.4826 * median_of(start);
  double largest = 0.0;
  for (int64_t i = 0; i < n; ++i) {
    largest = std::max(largest, std::fabs(values[i * channels + c] - s.baseline));
  }
  s.threshold = std::max(config.sigmas * sigma, config.min_fraction * largest);
  return s;
}

}  // namespace

void OnsetConfig::validate(const std::string& source) const {
  auto positive = [&](const char* key, double value) {
    if (!(value > 0.0)) config_value_error(source, key, "> 0", number_text(value));
  };
  positive("baseline_s", baseline_s);
  positive("hold_s", hold_s);
  if (!(sigmas >= 0.0)) config_value_error(source, "sigmas", ">= 0", number_text(sigmas));
  if (!(min_fraction >= 0.0 && min_fraction < 1.0)) {
    config_value_error(source, "min_fraction", "a value in [0, 1)", number_text(min_fraction));
  }
  if (!(level >= 0.0)) config_value_error(source, "level", ">= 0", number_text(level));
  if (level == 0.0 && sigmas == 0.0 && min_fraction == 0.0) {
    config_value_error(source, "level", "> 0 when sigmas and min_fraction are both 0", "0");
  }
}

std::string OnsetConfig::text() const {
  char line[256];
  const std::string channel = enum_name(channels);
  if (level > 0.0) {
    std::snprintf(line, sizeof line, "%s over %g for %g s against the first %g s", channel.c_str(),
                  level, hold_s, baseline_s);
  } else {
    std::snprintf(line, sizeof line,
                  "%s over max(%g sigma, %g%% of its range) for %g s against "
                  "the first %g s",
                  channel.c_str(), sigmas, 100.0 * min_fraction, hold_s, baseline_s);
  }
  return line;
}

Onset detect_onset(const std::vector<float>& values, int64_t channels, double rate_hz,
                   const OnsetConfig& config) {
  Onset onset;
  const int64_t n = channels > 0 ? static_cast<int64_t>(values.size()) / channels : 0;
  const int64_t baseline = std::max<int64_t>(3, std::llround(config.baseline_s * rate_hz));
  const int64_t hold = std::max<int64_t>(2, std::llround(config.hold_s * rate_hz));
  if (n < baseline + hold) return onset;
  for (int64_t c = 0; c < channels; ++c) {
    const ChannelStart start = channel_start(values, channels, c, baseline, config);
    int64_t run = 0;
    // Samples of the baseline itself never start an onset; the search stops at one found
    // earlier on another channel.
    const int64_t end = onset.sample >= 0 ? std::min(n, onset.sample + hold) : n;
    for (int64_t i = baseline; i < end; ++i) {
      run = std::fabs(values[i * channels + c] - start.baseline) > start.threshold ? run + 1 : 0;
      if (run == hold) {
        const int64_t first = i - hold + 1;
        if (onset.sample < 0 || first < onset.sample) {
          onset = {first, c, start.threshold, start.baseline};
        }
        break;
      }
    }
  }
  return onset;
}

}  // namespace craft::signals
