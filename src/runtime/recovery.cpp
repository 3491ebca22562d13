#include "runtime/recovery.h"

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "domain/robot.h"

namespace craft::runtime {

namespace {

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

}  // namespace

RecoveryTrajectory load_recovery_trajectory(const std::string& path) {
  const Json j = load_json_file(path);
  auto fail = [&](const std::string& field, const std::string& expected, const Json& found) {
    throw Error(path + ": " + field + ": expected " + expected + ", found " +
                (found.is_null() ? std::string("nothing") : found.dump().substr(0, 80)));
  };
  if (!j.is_object()) fail("top level", "a JSON object", j);
  if (j.value("format", Json()) != kRecoveryFormat) {
    fail("format", std::string("\"") + kRecoveryFormat + "\"", j.value("format", Json()));
  }
  const Json version = j.value("version", Json());
  if (version != 1 && version != kRecoveryFormatVersion) fail("version", "1 or 2", version);
  RecoveryTrajectory t;
  const Json rate = j.value("control_rate_hz", Json());
  if (!rate.is_number() || !(rate.get<double>() > 0))
    fail("control_rate_hz", "a positive rate", rate);
  t.control_rate_hz = rate.get<double>();
  const Json joints = j.value("joints", Json());
  if (!joints.is_array() || joints.empty()) fail("joints", "a non-empty array of names", joints);
  for (const auto& name : joints) {
    if (!name.is_string() || name.get<std::string>().empty()) fail("joints", "names", name);
    if (std::find(t.joints.begin(), t.joints.end(), name.get<std::string>()) != t.joints.end()) {
      fail("joints", "distinct names", name);
    }
    t.joints.push_back(name.get<std::string>());
  }
  const Json description = j.value("description", Json(""));
  if (!description.is_string()) fail("description", "a string", description);
  t.description = description.get<std::string>();
  const Json points = j.value("waypoints", Json());
  if (!points.is_array() || points.empty()) fail("waypoints", "a non-empty array of rows", points);
  for (size_t k = 0; k < points.size(); ++k) {
    const Json& row = points[k];
    const std::string field = "waypoints[" + std::to_string(k) + "]";
    if (!row.is_array() || static_cast<int64_t>(row.size()) != t.width()) {
      fail(field, std::to_string(t.width()) + " numbers (one per joint)", row);
    }
    std::vector<float> w;
    for (const auto& v : row) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) fail(field, "finite numbers", row);
      w.push_back(v.get<float>());
    }
    t.waypoints.push_back(std::move(w));
  }
  return t;
}

void save_recovery_trajectory(const std::string& path, const RecoveryTrajectory& trajectory) {
  Json points = Json::array();
  for (const auto& w : trajectory.waypoints) {
    Json row = Json::array();
    for (const float v : w) row.push_back(std::round(static_cast<double>(v) * 1e6) / 1e6);
    points.push_back(row);
  }
  write_json_atomic(path, Json{{"format", kRecoveryFormat},
                               {"version", kRecoveryFormatVersion},
                               {"control_rate_hz", trajectory.control_rate_hz},
                               {"joints", trajectory.joints},
                               {"description", trajectory.description},
                               {"waypoints", points}});
}

std::vector<int64_t> recovery_action_indices(const RecoveryTrajectory& trajectory,
                                             const std::vector<std::string>& action_names,
                                             const std::string& source) {
  return indices_of_names(trajectory.joints, action_names, source, "joints",
                          "the bundle's actions");
}

RecoveryPlayer::RecoveryPlayer(const RecoveryTrajectory* trajectory, std::vector<int64_t> indices,
                               int64_t action_dim)
    : trajectory_(trajectory),
      indices_(std::move(indices)),
      hold_(static_cast<size_t>(action_dim), 0.0f),
      offset_(static_cast<size_t>(trajectory->width()), 0.0f) {
  CRAFT_DEMAND(!trajectory->waypoints.empty(), "RecoveryPlayer: empty trajectory");
  CRAFT_DEMAND(static_cast<int64_t>(indices_.size()) == trajectory->width(),
               "RecoveryPlayer: one action index per joint");
  for (const int64_t i : indices_) {
    CRAFT_DEMAND(i >= 0 && i < action_dim, "RecoveryPlayer: action index out of range");
  }
}

void RecoveryPlayer::start(const float* current_action) {
  std::copy(current_action, current_action + hold_.size(), hold_.begin());
  for (size_t i = 0; i < offset_.size(); ++i) {
    offset_[i] = current_action[indices_[i]] - trajectory_->waypoints[0][i];
  }
  index_ = 0;
  active_ = true;
}

void RecoveryPlayer::next(float* action) {
  const size_t n = waypoint_count();
  const size_t k = std::min(index_, n - 1);
  const double fade_steps = std::max(1.0, 0.5 * static_cast<double>(n));
  const double keep = 1.0 - min_jerk(static_cast<double>(k) / fade_steps);
  std::copy(hold_.begin(), hold_.end(), action);
  for (size_t i = 0; i < offset_.size(); ++i) {
    action[indices_[i]] = static_cast<float>(trajectory_->waypoints[k][i] + keep * offset_[i]);
  }
  if (index_ < n) ++index_;
}

}  // namespace craft::runtime
