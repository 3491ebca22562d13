#include "rollout/fault_injection.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace craft::rollout {

void FaultOptions::validate(int64_t sensors) const {
  if (kind == FaultKind::kNone) return;
  if (!(at_s >= 0.0) || !std::isfinite(at_s)) {
    throw OptionError("fault_at_s",
                      "expected a rollout time >= 0 s, found " + std::to_string(at_s));
  }
  if (!(for_s >= 0.0) || !std::isfinite(for_s)) {
    throw OptionError("fault_for_s",
                      "expected seconds >= 0 (0: to the end), found " + std::to_string(for_s));
  }
  if (sensor < 0 || sensor >= sensors) {
    throw OptionError("fault_sensor", "expected a sensor index in [0, " +
                                          std::to_string(sensors - 1) + "] of the plant's " +
                                          std::to_string(sensors) + " tactile sensors, found " +
                                          std::to_string(sensor));
  }
  if (!(clock_step_back_s > 0.0)) {
    throw OptionError("fault_clock_step_back_s",
                      "expected seconds > 0, found " + std::to_string(clock_step_back_s));
  }
}

uint32_t detection_flag(FaultKind kind) {
  switch (kind) {
    case FaultKind::kFrozen:
      return runtime::kSensorFrozen;
    case FaultKind::kSaturated:
      return runtime::kSensorSaturated;
    case FaultKind::kDropout:
      return runtime::kSensorMissing;
    case FaultKind::kClock:
      return runtime::kClockFault;
    case FaultKind::kNone:
      break;
  }
  return 0;
}

FaultInjector::FaultInjector(const FaultOptions& options, int64_t sensors,
                             int64_t values_per_sensor)
    : options_(options),
      sensors_(sensors),
      values_per_sensor_(values_per_sensor),
      last_reading_(static_cast<size_t>(sensors * values_per_sensor), 0.0f) {
  options_.validate(sensors);
}

bool FaultInjector::apply(double t_s, runtime::Observation& in) {
  const int64_t width = sensors_ * values_per_sensor_;
  const int64_t n = in.tactile_samples;
  const bool active = options_.kind != FaultKind::kNone && t_s >= options_.at_s &&
                      (options_.for_s == 0.0 || t_s < options_.at_s + options_.for_s);
  if (options_.kind == FaultKind::kClock) {
    if (active) in.time_s -= options_.clock_step_back_s;
    const bool jumped = active != clock_shifted_;
    clock_shifted_ = active;
    return jumped;
  }
  if (!active) {
    if (n > 0) {
      std::copy(in.tactile + (n - 1) * width, in.tactile + n * width, last_reading_.begin());
      have_reading_ = true;
    }
    return false;
  }
  if (options_.kind == FaultKind::kDropout) {
    in.tactile_samples = 0;
    in.tactile = nullptr;
    return true;
  }
  buffer_.assign(in.tactile, in.tactile + n * width);
  const int64_t first = options_.sensor * values_per_sensor_;
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t m = 0; m < values_per_sensor_; ++m) {
      const auto c = static_cast<size_t>(first + m);
      float& value = buffer_[static_cast<size_t>(i * width) + c];
      if (options_.kind == FaultKind::kSaturated) {
        value = static_cast<float>(options_.full_scale_ut);
      } else if (have_reading_) {
        value = last_reading_[c];
      } else {
        last_reading_[c] = value;  // frozen from the first sample when none came before
      }
    }
    have_reading_ = true;
  }
  in.tactile = buffer_.data();
  return true;
}

std::optional<double> FaultRecord::latency_ms() const {
  if (!detected_s) return std::nullopt;
  return 1000.0 * (*detected_s - onset_s);
}

Json to_json(const FaultRecord& r) {
  const std::optional<double> latency = r.latency_ms();
  return {{"kind", enum_name(r.kind)},
          {"onset_s", r.onset_s},
          {"detected", r.detected_s.has_value()},
          {"detected_s", r.detected_s ? Json(*r.detected_s) : Json(nullptr)},
          {"detection_latency_ms", latency ? Json(*latency) : Json(nullptr)},
          {"false_recoveries", r.false_recoveries}};
}

}  // namespace craft::rollout
