#include "runtime/recovery.h"

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"

namespace craft::runtime {

namespace {

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

}  // namespace

RecoveryTrajectory load_recovery_trajectory(const std::string& path, int64_t action_dim) {
  const Json j = load_json_file(path);
  auto fail = [&](const std::string& field, const std::string& expected, const Json& found) {
    throw Error(path + ": " + field + ": expected " + expected + ", found " +
                (found.is_null() ? std::string("nothing") : found.dump().substr(0, 80)));
  };
  if (!j.is_object()) fail("top level", "a JSON object", j);
  if (j.value("format", Json()) != kRecoveryFormat) {
    fail("format", std::string("\"") + kRecoveryFormat + "\"", j.value("format", Json()));
  }
  if (j.value("version", Json()) != 1) fail("version", "1", j.value("version", Json()));
  RecoveryTrajectory t;
  const Json rate = j.value("control_rate_hz", Json());
  if (!rate.is_number() || !(rate.get<double>() > 0))
    fail("control_rate_hz", "a positive rate", rate);
  t.control_rate_hz = rate.get<double>();
  t.arm = j.value("arm", std::string("left"));
  if (t.arm != "left" && t.arm != "right") fail("arm", "\"left\" or \"right\"", j["arm"]);
  const Json joints = j.value("joints", Json());
  if (!joints.is_array() || joints.empty()) fail("joints", "a non-empty array of names", joints);
  for (const auto& name : joints) {
    if (!name.is_string()) fail("joints", "names", name);
    t.joints.push_back(name.get<std::string>());
  }
  t.first_action_index = t.arm == "left" ? 0 : action_dim / 2;
  if (t.first_action_index + t.width() > action_dim) {
    fail("joints",
         std::to_string(action_dim - t.first_action_index) + " names at most (action dim " +
             std::to_string(action_dim) + ")",
         joints);
  }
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
                               {"version", 1},
                               {"control_rate_hz", trajectory.control_rate_hz},
                               {"arm", trajectory.arm},
                               {"joints", trajectory.joints},
                               {"waypoints", points}});
}

RecoveryPlayer::RecoveryPlayer(const RecoveryTrajectory* trajectory, int64_t action_dim)
    : trajectory_(trajectory),
      hold_(static_cast<size_t>(action_dim), 0.0f),
      offset_(static_cast<size_t>(trajectory->width()), 0.0f) {
  CRAFT_DEMAND(!trajectory->waypoints.empty(), "RecoveryPlayer: empty trajectory");
}

void RecoveryPlayer::start(const float* current_action) {
  std::copy(current_action, current_action + hold_.size(), hold_.begin());
  const auto first = static_cast<size_t>(trajectory_->first_action_index);
  for (size_t i = 0; i < offset_.size(); ++i) {
    offset_[i] = current_action[first + i] - trajectory_->waypoints[0][i];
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
  const auto first = static_cast<size_t>(trajectory_->first_action_index);
  for (size_t i = 0; i < offset_.size(); ++i) {
    action[first + i] = static_cast<float>(trajectory_->waypoints[k][i] + keep * offset_[i]);
  }
  if (index_ < n) ++index_;
}

}  // namespace craft::runtime
