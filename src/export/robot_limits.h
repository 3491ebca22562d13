#pragma once
// The safety limits a bundle carries (runtime/safety.h), from the user's robot file or, by
// default, from what the training data did: each action entry's range and its largest change
// per control step, widened by a margin.

#include <string>
#include <vector>

#include "core/config.h"
#include "domain/robot.h"
#include "runtime/recovery.h"
#include "runtime/safety.h"

namespace craft::exporting {

using craft::to_json;

/// `craft export --set safety.*`: what the runtime does on a violation, and the margins of limits
/// derived from the data.
struct SafetySettings {
  bool enabled = true;
  runtime::SafetyAction on_violation = runtime::SafetyAction::kClamp;
  /// Position bounds: the range seen, widened on each side by position_margin x max(range, 1)
  /// in the entry's units (a joint the data never moved still gets room).
  double position_margin = 0.1;
  /// Largest change per step: (1 + step_margin) x max(the largest seen, 0.01 x max(range, 1)).
  double step_margin = 1.0;
  template <class V>
  void fields(V& v) {
    v("enabled", enabled);
    v("on_violation", on_violation);
    v("position_margin", position_margin);
    v("step_margin", step_margin);
  }
  void validate(const std::string& source = "") const;
};

/// A robot file ({"kind": "robot", "name", "joints": [{"name", "lower", "upper", "max_step"}]}):
/// the limits of the user's robot, one entry per action entry in any order (`craft export
/// --robot FILE`).
struct RobotLimitsFile {
  std::string kind;
  std::string name;
  std::string description;
  std::vector<runtime::JointLimits> joints;
  template <class V>
  void fields(V& v) {
    v("kind", kind);
    v("name", name);
    v("description", description);
    v("joints", joints);
  }
  void validate(const std::string& source = "") const;
};
RobotLimitsFile load_robot_limits_file(const std::string& path);

/// The limits of `file` in the order of `robot`'s action entries. Error naming the file and the
/// entries it lacks.
std::vector<runtime::JointLimits> limits_from_file(const RobotLimitsFile& file,
                                                   const std::string& path,
                                                   const RobotDescription& robot);

/// The limits `settings` derives from what the commands did in the training data (`ranges`, in
/// `robot`'s command order; domain/robot.h CommandRange) and from the recovery trajectory the
/// bundle replays (nullptr: none), which must fit them too. `data` names the data in errors.
std::vector<runtime::JointLimits> limits_from_ranges(std::vector<CommandRange> ranges,
                                                     const RobotDescription& robot,
                                                     const runtime::RecoveryTrajectory* recovery,
                                                     const SafetySettings& settings,
                                                     const std::string& data);

}  // namespace craft::exporting
