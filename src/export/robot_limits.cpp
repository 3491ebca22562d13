#include "export/robot_limits.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/text.h"
#include "datasets/episode.h"

namespace craft::runtime {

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
  SafetyConfig limits;
  limits.joints = joints;
  limits.validate(source);
}

RobotLimitsFile load_robot_limits_file(const std::string& path) {
  return parse_fields<RobotLimitsFile>(JsonFields(load_json_file(path), "", path));
}

std::vector<JointLimits> limits_from_file(const RobotLimitsFile& file, const std::string& path,
                                          const RobotDescription& robot) {
  std::vector<JointLimits> out;
  std::vector<std::string> missing, names;
  for (const JointLimits& j : file.joints) names.push_back(j.name);
  for (const std::string& name : robot.action_names) {
    const auto it = std::find_if(file.joints.begin(), file.joints.end(),
                                 [&](const JointLimits& j) { return j.name == name; });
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

/// What one action entry did in the data.
struct Seen {
  double lower = std::numeric_limits<double>::infinity();
  double upper = -std::numeric_limits<double>::infinity();
  double step = 0.0;  ///< the largest change between consecutive commands

  void value(double v) {
    lower = std::min(lower, v);
    upper = std::max(upper, v);
  }
  void change(double from, double to) { step = std::max(step, std::abs(to - from)); }
};

/// The episode's commands, and its joints where they name an action entry: the first command
/// after the recorded pose is one step too.
void add_episode(const Episode& ep, const RobotDescription& robot, std::vector<Seen>& seen) {
  const int64_t steps = ep.num_steps();
  for (size_t i = 0; i < seen.size(); ++i) {
    const auto joint =
        std::find(robot.joint_names.begin(), robot.joint_names.end(), robot.action_names[i]);
    const int64_t j = joint == robot.joint_names.end() ? -1 : joint - robot.joint_names.begin();
    const int64_t a = static_cast<int64_t>(i);
    for (int64_t t = 0; t < steps; ++t) {
      seen[i].value(ep.action.row(t)[a]);
      if (j >= 0) seen[i].value(ep.qpos.row(t)[j]);
      if (t > 0) seen[i].change(ep.action.row(t - 1)[a], ep.action.row(t)[a]);
    }
    if (j >= 0 && steps > 0) seen[i].change(ep.qpos.row(0)[j], ep.action.row(0)[a]);
  }
}

void add_recovery(const RecoveryTrajectory& recovery, const RobotDescription& robot,
                  std::vector<Seen>& seen) {
  const std::vector<int64_t> indices =
      recovery_action_indices(recovery, robot.action_names, "the bundle's recovery");
  for (size_t k = 0; k < recovery.waypoints.size(); ++k) {
    for (size_t i = 0; i < indices.size(); ++i) {
      Seen& s = seen[static_cast<size_t>(indices[i])];
      s.value(recovery.waypoints[k][i]);
      if (k > 0) s.change(recovery.waypoints[k - 1][i], recovery.waypoints[k][i]);
    }
  }
}

}  // namespace

std::vector<JointLimits> limits_from_data(const std::vector<std::string>& files,
                                          const RobotDescription& robot,
                                          const RecoveryTrajectory* recovery,
                                          const SafetySettings& settings) {
  std::vector<Seen> seen(robot.action_names.size());
  EpisodeReadOptions read;
  read.images = false;
  for (const std::string& file : files) add_episode(read_episode(file, read), robot, seen);
  if (recovery) add_recovery(*recovery, robot, seen);
  std::vector<JointLimits> limits;
  for (size_t i = 0; i < seen.size(); ++i) {
    const Seen& s = seen[i];
    const double scale = std::max(s.upper - s.lower, 1.0);
    const double margin = settings.position_margin * scale;
    JointLimits j;
    j.name = robot.action_names[i];
    j.lower = s.lower - margin;
    j.upper = s.upper + margin;
    j.max_step = (1.0 + settings.step_margin) * std::max(s.step, 0.01 * scale);
    limits.push_back(j);
  }
  return limits;
}

}  // namespace craft::runtime
