#pragma once
// Sensor faults injected into the tactile stream the runtime sees in a closed-loop rollout
// (`craft rollout --fault`), as a real skin fails: the plant and its truth are untouched, only
// what reaches Runtime::step changes. The rollout then scores whether the runtime's sensor
// health caught the fault, how fast, and whether the faulty sensor started a recovery.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "craft/runtime.h"

namespace craft::rollout {

enum class FaultKind : uint8_t {
  kNone,
  kFrozen,     ///< the sensor's magnetometers repeat their last reading before the onset
  kSaturated,  ///< the sensor's magnetometers read the full scale (saturation_high_ut)
  kDropout,    ///< no tactile packet arrives (both sensors: they share one packet)
  /// time_s jumps back by clock_step_back_s at the onset, and forward again when the fault
  /// ends: the fault is those jumps, the steps between see a consistent (shifted) clock.
  kClock,
};
constexpr std::array<EnumName<FaultKind>, 5> enum_names(FaultKind) {
  return {{{FaultKind::kNone, "none"},
           {FaultKind::kFrozen, "frozen"},
           {FaultKind::kSaturated, "saturated"},
           {FaultKind::kDropout, "dropout"},
           {FaultKind::kClock, "clock"}}};
}

struct FaultOptions {
  FaultKind kind = FaultKind::kNone;
  double at_s = 2.0;           ///< onset, rollout time
  double for_s = 0.0;          ///< how long it lasts; 0 = to the end of the rollout
  int64_t sensor = 0;          ///< which tactile sensor (pad) freezes or saturates
  double full_scale_ut = 0.0;  ///< the saturated reading; 0 = the bundle's saturation_high_ut
  double clock_step_back_s = 0.5;
  /// OptionError naming the bad option; `sensors`: the plant's tactile sensors.
  void validate(int64_t sensors) const;
};

/// The StepFlag bit that reports `kind`.
uint32_t detection_flag(FaultKind kind);

/// Rewrites a step's runtime::Observation while the fault is active. One per rollout.
class FaultInjector {
 public:
  /// `values_per_sensor`: M taxels, or M x 3 for field vectors. Throws OptionError for bad
  /// options (a fault sensor the plant does not have, say).
  FaultInjector(const FaultOptions& options, int64_t sensors, int64_t values_per_sensor);
  /// Applies the fault at plant time `t_s` to `in`, whose tactile points at the plant's samples
  /// [n, sensors, values_per_sensor]; `in` may then point into this injector's buffer. Returns
  /// whether `in` is faulty at this step.
  bool apply(double t_s, runtime::Observation& in);

 private:
  FaultOptions options_;
  int64_t sensors_ = 0;
  int64_t values_per_sensor_ = 0;
  std::vector<float> last_reading_;  ///< [sensors * values per sensor], before the onset
  bool have_reading_ = false;
  bool clock_shifted_ = false;
  std::vector<float> buffer_;
};

/// What a rollout's fault did: the record's "fault" in summary.json.
struct FaultRecord {
  FaultKind kind = FaultKind::kNone;
  double onset_s = 0.0;
  std::optional<double> detected_s;  ///< the first step at or after the onset that flagged it
  /// Recoveries the runtime started while the fault was active: started by the faulty sensor.
  int64_t false_recoveries = 0;
  std::optional<double> latency_ms() const;
};
Json to_json(const FaultRecord& record);

}  // namespace craft::rollout
