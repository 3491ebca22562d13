#include "export/robot_limits.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/text.h"

namespace craft::exporting {

void SafetySettings::validate(const std::string& source) const {
  if (!(position_margin >= 0.0) || !std::isfinite(position_margin)) {
    config_value_error(source, "safety.position_margin", ">= 0", number_text(position_margin));
  }
  if (!(step_margin >= 0.0) || !std::isfinite(step_margin)) {
    config_value_error(source, "safety.step_margin", ">= 0", number_text(step_margin));
  }
}

void RobotLimitsFile::validate(const std::string& source) const {
  if (kind != "robot") config_value_error(source, "kind", "\"robot\"", "\"" + kind + "\"");
  runtime::validate_joint_limits(joints, source, "joints");
}

RobotLimitsFile load_robot_limits_file(const std::string& path) {
  return parse_fields<RobotLimitsFile>(JsonFields(load_json_file(path), "", path));
}

std::vector<runtime::JointLimits> limits_from_file(const RobotLimitsFile& file,
                                                   const std::string& path,
                                                   const RobotDescription& robot) {
  std::vector<runtime::JointLimits> out;
  std::vector<std::string> missing, names;
  for (const runtime::JointLimits& j : file.joints) names.push_back(j.name);
  for (const std::string& name : robot.action_names) {
    const auto it = std::find_if(file.joints.begin(), file.joints.end(),
                                 [&](const runtime::JointLimits& j) { return j.name == name; });
    if (it == file.joints.end()) {
      missing.push_back(name);
    } else {
      out.push_back(*it);
    }
  }
  if (!missing.empty()) {
    throw Error(path + ": joints: expected limits for every action entry of the robot (" +
                names_text(robot.action_names) + "), found none for " + join(missing) +
                " (the file names " + names_text(names) + ")");
  }
  return out;
}

namespace {

/// The recovery's waypoints as ranges of the commands it drives (the others: as in `ranges`).
std::vector<CommandRange> recovery_ranges(const runtime::RecoveryTrajectory& recovery,
                                          const RobotDescription& robot,
                                          std::vector<CommandRange> ranges) {
  const std::vector<int64_t> indices =
      runtime::recovery_action_indices(recovery, robot.action_names, "the bundle's recovery");
  for (size_t i = 0; i < indices.size(); ++i) {
    CommandRange& r = ranges[static_cast<size_t>(indices[i])];
    for (size_t k = 0; k < recovery.waypoints.size(); ++k) {
      const double v = recovery.waypoints[k][i];
      r.lower = std::min(r.lower, v);
      r.upper = std::max(r.upper, v);
      if (k > 0) r.max_step = std::max(r.max_step, std::abs(v - recovery.waypoints[k - 1][i]));
    }
  }
  return ranges;
}

}  // namespace

std::vector<runtime::JointLimits> limits_from_ranges(std::vector<CommandRange> ranges,
                                                     const RobotDescription& robot,
                                                     const runtime::RecoveryTrajectory* recovery,
                                                     const SafetySettings& settings,
                                                     const std::string& data) {
  std::vector<std::string> names;
  for (const CommandRange& r : ranges) names.push_back(r.name);
  if (names != robot.action_names) {
    throw Error(data + ": expected what the robot's commands (" + names_text(robot.action_names) +
                ") did in the data, to derive safety limits from, found ranges of " +
                (names.empty() ? std::string("none") : names_text(names)) +
                " (give --robot FILE, or --set safety.enabled=false)");
  }
  if (recovery) ranges = recovery_ranges(*recovery, robot, std::move(ranges));
  std::vector<runtime::JointLimits> limits;
  for (const CommandRange& r : ranges) {
    const double scale = std::max(r.upper - r.lower, 1.0);
    const double margin = settings.position_margin * scale;
    limits.push_back({r.name, r.lower - margin, r.upper + margin,
                      (1.0 + settings.step_margin) * std::max(r.max_step, 0.01 * scale)});
  }
  return limits;
}

}  // namespace craft::exporting
