#include "export/recovery_cut.h"

#include <algorithm>
#include <cstdio>

#include "core/fs.h"
#include "core/text.h"

namespace craft::exporting {

runtime::RecoveryTrajectory cut_recovery(const RecoveryCut& cut) {
  datasets::EpisodeReadOptions read;
  read.images = false;
  const Episode ep = datasets::read_episode(cut.episode, read);
  const RobotDescription robot = episode_robot(ep);
  const std::vector<std::string> joints = cut.joints.empty() ? robot.action_names : cut.joints;
  for (size_t i = 0; i < joints.size(); ++i) {
    if (std::find(joints.begin(), joints.begin() + static_cast<long>(i), joints[i]) !=
        joints.begin() + static_cast<long>(i)) {
      throw OptionError("joints",
                        "expected distinct command names, found '" + joints[i] + "' twice");
    }
  }
  const std::vector<int64_t> indices = indices_of_names(joints, robot.action_names, cut.episode,
                                                        "joints", "the episode's action entries");
  const auto time_of = [&](int64_t t) {
    return ep.t.empty() ? static_cast<double>(t) / ep.control_rate_hz : ep.t[t];
  };
  const double start_s = time_of(0), end_s = time_of(ep.num_steps() - 1);
  if (!(cut.from_s < cut.to_s) || cut.from_s < start_s - 1e-9 || cut.to_s > end_s + 1e-9) {
    throw OptionError("from_s",
                      "expected a time range inside the episode (" + number_text(start_s) + " to " +
                          number_text(end_s) + " s, " + cut.episode + ") with from < to, found " +
                          number_text(cut.from_s) + " to " + number_text(cut.to_s) + " s");
  }
  runtime::RecoveryTrajectory trajectory;
  trajectory.control_rate_hz = ep.control_rate_hz;
  trajectory.joints = joints;
  for (int64_t t = 0; t < ep.num_steps(); ++t) {
    const double time_s = time_of(t);
    if (time_s < cut.from_s - 1e-9 || time_s > cut.to_s + 1e-9) continue;
    std::vector<float> waypoint;
    for (const int64_t i : indices) waypoint.push_back(ep.action.row(t)[i]);
    trajectory.waypoints.push_back(std::move(waypoint));
  }
  if (trajectory.waypoints.size() < 2) {
    throw OptionError("to_s", "expected a range of at least 2 control steps at " +
                                  number_text(ep.control_rate_hz) + " Hz, found " +
                                  std::to_string(trajectory.waypoints.size()) + " in " +
                                  cut.episode);
  }
  char description[256];
  std::snprintf(description, sizeof description, "cut from %s, %.3f-%.3f s (%zu steps)",
                base_name(cut.episode).c_str(), cut.from_s, cut.to_s, trajectory.waypoints.size());
  trajectory.description = description;
  return trajectory;
}

}  // namespace craft::exporting
