#pragma once
// The robot's safety limits over the whole planned chunk (docs/closed-loop.md, "Safety
// limits"): per action entry, position bounds and the largest change per control step. The
// runtime checks every command it is about to send, and the rest of the chunk the policy has
// planned after it, so a chunk that will leave the limits is seen when it is predicted rather
// than when its bad step comes. A command outside the limits is clamped into them or replaced by
// the last command, as the bundle says, and StepResult::flags says so.
//
// The limits come from the user's robot file, or by default from the range the training data
// covers with a margin (`craft export`); they are recorded in the bundle's manifest.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::runtime {

using craft::to_json;

/// What the runtime does with a command outside the limits.
enum class SafetyAction : uint8_t {
  kClamp,  ///< clamp each entry into its bounds and its step from the last command (default)
  kHold,   ///< send the last command instead, and drop the planned chunk (the policy queries anew)
};
constexpr std::array<EnumName<SafetyAction>, 2> enum_names(SafetyAction) {
  return {{{SafetyAction::kClamp, "clamp"}, {SafetyAction::kHold, "hold"}}};
}

/// One action entry's limits, in its own units (rad for a revolute joint, m for a gripper).
struct JointLimits {
  std::string name;
  double lower = 0.0;
  double upper = 0.0;
  double max_step = 0.0;  ///< the largest change between two consecutive commands
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("lower", lower);
    v("upper", upper);
    v("max_step", max_step);
  }
};

/// The bundle's "safety" (manifest.json), and the robot file's ({"kind": "robot",
/// "joints": [...]}, `craft export --robot`).
struct SafetyConfig {
  bool enabled = true;  ///< false: no command is checked (a bundle from before limits existed)
  SafetyAction on_violation = SafetyAction::kClamp;
  /// Where the limits came from: "data" (the training data's range with a margin) or the robot
  /// file's path.
  std::string source;
  std::vector<JointLimits> joints;  ///< one per action entry of the bundle, in its order
  template <class V>
  void fields(V& v) {
    v("enabled", enabled);
    v("on_violation", on_violation);
    v("source", source);
    v("joints", joints);
  }
  /// Error naming the joint and field: lower <= upper, max_step > 0, all finite, names distinct.
  void validate(const std::string& source_name = "") const;
};

/// The checks of SafetyConfig::validate on `joints`, named "<field>[i]" in messages.
void validate_joint_limits(const std::vector<JointLimits>& joints, const std::string& source,
                           const std::string& field);

/// Applies a SafetyConfig to one command at a time. Allocates nothing after construction.
class SafetyLimiter {
 public:
  SafetyLimiter() = default;
  /// `config.joints` must be `action_names`, in order: Error "<source>: safety.joints: ..."
  /// naming the first one that differs.
  SafetyLimiter(SafetyConfig config, const std::vector<std::string>& action_names,
                const std::string& source);
  bool enabled() const { return config_.enabled && !config_.joints.empty(); }
  const SafetyConfig& config() const { return config_; }

  /// The command about to be sent, `action` [A], after the last one, `previous` [A] (NaN for an
  /// entry never commanded), and the actions planned after it, `planned` [n, A] (n = 0: none).
  /// A command outside the limits is clamped into the bounds, then to within max_step of
  /// `previous` (so a last command outside the bounds is left gradually); with on_violation "hold"
  /// (unless `clamp_only`) it, or any command of an unsafe plan, is replaced by `previous`, and the
  /// caller drops the plan. Returns the StepFlag bits: kSafetyLimited when the command was changed,
  /// kUnsafePlan when a planned action would leave the limits.
  uint32_t apply(float* action, const float* previous, const float* planned, int64_t n,
                 bool clamp_only) const;

 private:
  /// Whether `action` keeps the bounds and a step of at most max_step from `previous`.
  bool within(const float* action, const float* previous) const;
  SafetyConfig config_;
};

}  // namespace craft::runtime
