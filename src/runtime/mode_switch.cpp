#include "runtime/mode_switch.h"

#include <array>
#include <utility>

#include "domain/episode.h"

namespace craft::runtime {

constexpr std::array<EnumName<Mode>, 3> enum_names(Mode) {
  return {{{Mode::kPolicy, "policy"},
           {Mode::kRecovery, "recovery"},
           {Mode::kAwaitReset, "await_reset"}}};
}

const char* mode_name(Mode mode) {
  return enum_name(mode);
}

namespace {

constexpr std::array<std::pair<uint32_t, const char*>, 14> kStepFlagNames = {{
    {kHeld, "held"},
    {kTactileMissing, "tactile_missing"},
    {kNonFiniteInput, "non_finite_input"},
    {kNonFiniteOutput, "non_finite_output"},
    {kDeadlineMiss, "deadline_miss"},
    {kImageMissing, "image_missing"},
    {kWarmingUp, "warming_up"},
    {kSensorFrozen, "sensor_frozen"},
    {kSensorSaturated, "sensor_saturated"},
    {kSensorMissing, "sensor_missing"},
    {kClockFault, "clock_fault"},
    {kSafeStop, "safe_stop"},
    {kSafetyLimited, "safety_limited"},
    {kUnsafePlan, "unsafe_plan"},
}};

}  // namespace

const char* step_flag_name(uint32_t flag) {
  for (const auto& [bit, name] : kStepFlagNames) {
    if (bit == flag) return name;
  }
  return nullptr;
}

void ModeSwitchConfig::validate(const std::string& source) const {
  if (resume_grace_steps < 0) {
    config_value_error(source, "runtime.resume_grace_steps", ">= 0",
                       std::to_string(resume_grace_steps));
  }
}

ModeSwitch::ModeSwitch(ModeSwitchConfig config) : config_(config) {}

void ModeSwitch::reset() {
  mode_ = Mode::kPolicy;
  recoveries_ = 0;
  grace_left_ = 0;
}

ModeTransition ModeSwitch::update(int confirmed_affordance, bool recovery_done, bool torque_reset,
                                  bool sensors_healthy) {
  ModeTransition t;
  switch (mode_) {
    case Mode::kPolicy:
      if (grace_left_ > 0) {
        --grace_left_;
      } else if (config_.recovery_enabled && sensors_healthy &&
                 confirmed_affordance == static_cast<int>(Affordance::kFailure)) {
        mode_ = Mode::kRecovery;
        ++recoveries_;
        t.entered_recovery = true;
      }
      break;
    case Mode::kRecovery:
      if (recovery_done) mode_ = Mode::kAwaitReset;
      break;
    case Mode::kAwaitReset:
      if (torque_reset) {
        mode_ = Mode::kPolicy;
        grace_left_ = config_.resume_grace_steps;
        t.resumed = true;
      }
      break;
  }
  t.mode = mode_;
  return t;
}

}  // namespace craft::runtime
