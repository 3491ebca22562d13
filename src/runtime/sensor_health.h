#pragma once
// Tactile sensor health for the robot runtime (docs/reliability.md): a real skin fails in ways
// the estimator was never trained on. A magnetometer that freezes (repeats its last reading),
// saturates (pins at its range), drops packets in bursts, or a clock that goes back or jumps
// would otherwise be decoded into a confident affordance, and could start a recovery.
// The monitor sees every sample the runtime receives and reports, per step, which channels are
// unhealthy and why; the runtime then keeps the estimator's state out of the mode switch and
// does what the bundle's sensor_health.on_fault says.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::runtime {

using craft::to_json;

/// What the control loop does while a sensor is unhealthy. In every case the affordance filter
/// holds its state, no recovery starts, and once the sensors are healthy again the tactile
/// history and the filter restart (warming up) so no faulty sample reaches a later decision.
enum class FaultAction : uint8_t {
  kHold,      ///< hold the last command while the fault lasts; resume when it clears (default)
  kContinue,  ///< the policy keeps driving without perception
  kStop,      ///< hold the last command in every mode until reset(); a recovery stops too
};
constexpr std::array<EnumName<FaultAction>, 3> enum_names(FaultAction) {
  return {{{FaultAction::kHold, "hold"},
           {FaultAction::kContinue, "continue"},
           {FaultAction::kStop, "stop"}}};
}

/// The bundle's "sensor_health" (manifest.json). The defaults suit the paper's skin: an
/// MLX90393 at gain 5, resolution 0 (0.15 µT per LSB, 16 bits), sampled at 0.1-1 kHz.
struct SensorHealthConfig {
  /// false: no channel is ever flagged (a sensor that legitimately repeats readings, or an A/B
  /// comparison); the loop then behaves as before sensor health existed.
  bool enabled = true;
  /// A channel whose reading stays within frozen_tolerance_ut of one value this long is frozen.
  /// A live magnetometer's noise (0.5-1 µT RMS) moves it every few samples.
  double frozen_after_s = 0.1;
  double frozen_tolerance_ut = 0.0;
  /// This many readings in a row within the tolerance make a channel suspect before it counts
  /// as frozen: a recovery then waits for it to change, so that the first samples of a freeze
  /// cannot start one. Healthy noise repeats a reading a few times at most (5 in 150 s of the
  /// paper skin's 10 channels of 0.5-1 uT noise).
  int64_t suspect_repeats = 10;
  /// A reading at or beyond these limits, sample after sample for saturated_after_s, is
  /// saturated: ±32768 LSB × 0.15 µT.
  double saturation_low_ut = -4915.2;
  double saturation_high_ut = 4915.2;
  double saturated_after_s = 0.02;
  /// No tactile sample for this long is a missing sensor (a single late packet is not).
  double missing_after_s = 0.1;
  /// A step whose time_s is earlier than the last one, or later by more than this, is a clock
  /// fault.
  double clock_jump_s = 0.1;
  FaultAction on_fault = FaultAction::kHold;
  template <class V>
  void fields(V& v) {
    v("enabled", enabled);
    v("frozen_after_s", frozen_after_s);
    v("frozen_tolerance_ut", frozen_tolerance_ut);
    v("suspect_repeats", suspect_repeats);
    v("saturation_low_ut", saturation_low_ut);
    v("saturation_high_ut", saturation_high_ut);
    v("saturated_after_s", saturated_after_s);
    v("missing_after_s", missing_after_s);
    v("clock_jump_s", clock_jump_s);
    v("on_fault", on_fault);
  }
  void validate(const std::string& source = "") const;
};

/// Per-channel frozen, saturated and missing detection, and the clock check, over the samples
/// one step at a time. Buffers are sized once; update() does not allocate.
class SensorHealthMonitor {
 public:
  SensorHealthMonitor() = default;
  SensorHealthMonitor(const SensorHealthConfig& config, int64_t channels, double tactile_rate_hz);
  /// A new episode: forgets every channel's history and the clock.
  void reset();
  /// One control step at `time_s` with its finite samples [n, channels] (n = 0: none arrived).
  /// Writes ChannelHealth bits into channel_health [channels] and returns the StepFlag bits
  /// (kSensorFrozen, kSensorSaturated, kSensorMissing, kClockFault) of this step.
  uint32_t update(double time_s, const float* samples, int64_t n, uint8_t* channel_health);
  /// After update(): a channel repeats its reading suspect_repeats times or more, or a sample
  /// of this step was at a range limit. Not yet a fault, but no reason to start a recovery.
  bool suspect() const { return suspect_; }
  const SensorHealthConfig& config() const { return config_; }

 private:
  struct Channel {
    float anchor = 0.0f;        ///< the value the channel has stayed near
    int64_t unchanged = -1;     ///< samples within tolerance of anchor; -1: none seen yet
    int64_t saturated_run = 0;  ///< consecutive samples at a limit
  };
  SensorHealthConfig config_;
  std::vector<Channel> channels_;
  int64_t frozen_samples_ = 1;     ///< frozen_after_s in samples
  int64_t saturated_samples_ = 1;  ///< saturated_after_s in samples
  bool suspect_ = false;
  bool have_time_ = false;
  double last_time_s_ = 0.0;
  double last_sample_time_s_ = 0.0;  ///< of the last step with samples (or the first step)
};

}  // namespace craft::runtime
