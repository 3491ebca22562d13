#include "runtime/sensor_health.h"

#include <algorithm>
#include <cmath>

#include "craft/runtime.h"

namespace craft::runtime {

void SensorHealthConfig::validate(const std::string& source) const {
  const struct {
    const char* key;
    double value;
  } durations[] = {{"sensor_health.frozen_after_s", frozen_after_s},
                   {"sensor_health.saturated_after_s", saturated_after_s},
                   {"sensor_health.missing_after_s", missing_after_s},
                   {"sensor_health.clock_jump_s", clock_jump_s}};
  for (const auto& d : durations) {
    if (!(d.value > 0) || !std::isfinite(d.value)) {
      config_value_error(source, d.key, "a duration > 0 s", std::to_string(d.value));
    }
  }
  if (suspect_repeats < 1) {
    config_value_error(source, "sensor_health.suspect_repeats", ">= 1",
                       std::to_string(suspect_repeats));
  }
  if (!(frozen_tolerance_ut >= 0) || !std::isfinite(frozen_tolerance_ut)) {
    config_value_error(source, "sensor_health.frozen_tolerance_ut", ">= 0",
                       std::to_string(frozen_tolerance_ut));
  }
  if (!(saturation_low_ut < saturation_high_ut)) {
    config_value_error(
        source, "sensor_health.saturation_low_ut",
        "a limit below saturation_high_ut (" + std::to_string(saturation_high_ut) + ")",
        std::to_string(saturation_low_ut));
  }
}

SensorHealthMonitor::SensorHealthMonitor(const SensorHealthConfig& config, int64_t channels,
                                         double tactile_rate_hz)
    : config_(config), channels_(static_cast<size_t>(channels)) {
  config_.validate();
  const auto samples = [&](double s) {
    return std::max<int64_t>(1, std::llround(s * tactile_rate_hz));
  };
  frozen_samples_ = samples(config_.frozen_after_s);
  saturated_samples_ = samples(config_.saturated_after_s);
}

void SensorHealthMonitor::reset() {
  for (Channel& c : channels_) c = Channel{};
  have_time_ = false;
}

uint32_t SensorHealthMonitor::update(double time_s, const float* samples, int64_t n,
                                     uint8_t* channel_health) {
  // Control times are sums of periods: 0.12 - 0.02 is a hair under 0.1.
  constexpr double kTimeSlack_s = 1e-9;
  uint32_t flags = 0;
  suspect_ = false;
  if (!config_.enabled) {
    std::fill(channel_health, channel_health + channels_.size(), uint8_t{0});
    return flags;
  }
  if (!std::isfinite(time_s)) {
    flags |= kClockFault;
  } else {
    if (have_time_) {
      const double dt = time_s - last_time_s_;
      if (dt < 0 || dt > config_.clock_jump_s + kTimeSlack_s) flags |= kClockFault;
    } else {
      last_sample_time_s_ = time_s;
    }
    have_time_ = true;
    last_time_s_ = time_s;
  }
  const auto width = static_cast<int64_t>(channels_.size());
  const bool missing =
      n == 0 && time_s - last_sample_time_s_ >= config_.missing_after_s - kTimeSlack_s;
  if (n > 0 && std::isfinite(time_s)) last_sample_time_s_ = time_s;
  const auto tolerance = static_cast<float>(config_.frozen_tolerance_ut);
  for (int64_t c = 0; c < width; ++c) {
    Channel& channel = channels_[static_cast<size_t>(c)];
    // A fault anywhere in this step's samples counts, though it may have ended by the last;
    // without samples the channel stays as it was. unchanged counts the repeats after the
    // first reading: frozen_samples_ of them span frozen_after_s.
    bool frozen = n == 0 && channel.unchanged >= frozen_samples_;
    bool saturated = n == 0 && channel.saturated_run >= saturated_samples_;
    for (int64_t i = 0; i < n; ++i) {
      const float x = samples[i * width + c];
      if (channel.unchanged < 0 || std::fabs(x - channel.anchor) > tolerance) {
        channel.anchor = x;
        channel.unchanged = 0;
      } else {
        ++channel.unchanged;
      }
      const bool at_limit = x <= config_.saturation_low_ut || x >= config_.saturation_high_ut;
      channel.saturated_run = at_limit ? channel.saturated_run + 1 : 0;
      suspect_ = suspect_ || at_limit;
      frozen = frozen || channel.unchanged >= frozen_samples_;
      saturated = saturated || channel.saturated_run >= saturated_samples_;
    }
    suspect_ = suspect_ || channel.unchanged >= config_.suspect_repeats;
    uint8_t health = 0;
    if (frozen) health |= kChannelFrozen;
    if (saturated) health |= kChannelSaturated;
    if (missing) health |= kChannelMissing;
    channel_health[c] = health;
    if (health & kChannelFrozen) flags |= kSensorFrozen;
    if (health & kChannelSaturated) flags |= kSensorSaturated;
  }
  if (missing) flags |= kSensorMissing;
  return flags;
}

}  // namespace craft::runtime
