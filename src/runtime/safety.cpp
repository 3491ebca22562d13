#include "runtime/safety.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/text.h"
#include "craft/runtime.h"
#include "domain/robot.h"

namespace craft::runtime {

void SafetyConfig::validate(const std::string& source_name) const {
  validate_joint_limits(joints, source_name, "safety.joints");
}

void validate_joint_limits(const std::vector<JointLimits>& joints, const std::string& source_name,
                           const std::string& list) {
  std::set<std::string> names;
  for (size_t i = 0; i < joints.size(); ++i) {
    const JointLimits& j = joints[i];
    const std::string field = list + "[" + std::to_string(i) + "]";
    if (j.name.empty() || !names.insert(j.name).second) {
      config_value_error(source_name, field + ".name", "distinct, non-empty names",
                         "\"" + j.name + "\"");
    }
    if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || !(j.lower <= j.upper)) {
      config_value_error(source_name, field + " (" + j.name + ")",
                         "finite bounds with lower <= upper",
                         "[" + number_text(j.lower) + ", " + number_text(j.upper) + "]");
    }
    if (!std::isfinite(j.max_step) || !(j.max_step > 0.0)) {
      config_value_error(source_name, field + ".max_step (" + j.name + ")",
                         "a change per control step > 0", number_text(j.max_step));
    }
  }
}

SafetyLimiter::SafetyLimiter(SafetyConfig config, const std::vector<std::string>& action_names,
                             const std::string& source)
    : config_(std::move(config)) {
  config_.validate(source);
  if (config_.joints.empty()) return;
  std::vector<std::string> names;
  for (const JointLimits& j : config_.joints) names.push_back(j.name);
  if (names != action_names) {
    config_value_error(source, "safety.joints",
                       "the bundle's " + std::to_string(action_names.size()) + " action entries (" +
                           names_text(action_names) + ")",
                       std::to_string(names.size()) + " (" + names_text(names) + ")");
  }
}

bool SafetyLimiter::within(const float* action, const float* previous) const {
  for (size_t i = 0; i < config_.joints.size(); ++i) {
    const JointLimits& j = config_.joints[i];
    const double a = action[i];
    if (!(a >= j.lower && a <= j.upper)) return false;
    // An entry never commanded before (NaN) has no step to limit.
    if (std::isfinite(previous[i]) && !(std::abs(a - previous[i]) <= j.max_step)) return false;
  }
  return true;
}

uint32_t SafetyLimiter::apply(float* action, const float* previous, const float* planned, int64_t n,
                              bool clamp_only) const {
  if (!enabled()) return 0;
  const auto width = static_cast<int64_t>(config_.joints.size());
  uint32_t flags = 0;
  const float* before = action;
  for (int64_t k = 0; k < n; ++k) {
    const float* next = planned + k * width;
    if (!within(next, before)) {
      flags |= kUnsafePlan;
      break;
    }
    before = next;
  }
  // Holding drops the rest of the chunk too (the caller asks the policy anew), so a chunk that
  // is to leave the limits is not started.
  const bool hold = config_.on_violation == SafetyAction::kHold && !clamp_only;
  if (within(action, previous) && !(hold && (flags & kUnsafePlan))) return flags;
  flags |= kSafetyLimited;
  for (int64_t i = 0; i < width; ++i) {
    if (hold && std::isfinite(previous[i])) {
      action[i] = previous[i];
      continue;
    }
    // Into the bounds, then within a step of the last command: a last command outside the
    // bounds (the pose the robot started in) is left a step at a time, never in a jump.
    const JointLimits& j = config_.joints[static_cast<size_t>(i)];
    double a = std::clamp(static_cast<double>(action[i]), j.lower, j.upper);
    if (std::isfinite(previous[i])) {
      a = std::clamp(a, previous[i] - j.max_step, previous[i] + j.max_step);
    }
    action[i] = static_cast<float>(a);
  }
  return flags;
}

}  // namespace craft::runtime
