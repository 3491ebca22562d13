#include "sim/recovery.h"

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/fs.h"
#include "sim/scripted_expert.h"

namespace craft::sim {
namespace {
constexpr const char* kFormat = "craft-recovery-trajectory";
constexpr double kLiftS = 0.8;
constexpr double kSafeS = 1.0;
constexpr double kHoldS = 0.2;

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}
}  // namespace

std::string default_recovery_path() {
  return data_path("assets/recovery_left_arm.json");
}

RecoveryTrajectory record_recovery_trajectory(const SimConfig& config) {
  SimConfig c = config;
  c.render = false;
  c.screw_jitter_mm = 0.0;
  c.screw_yaw_jitter_deg = 0.0;
  UnscrewSim sim(c);
  sim.reset(0, TorqueCondition::kInsufficient);
  const auto head = sim.screw_head_pose().pos;
  Pose seated;
  seated.rot = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
  seated.pos = {head[0], head[1], head[2] - 0.005};
  std::array<float, kArmJoints> q{};
  for (int j = 0; j < kArmJoints; ++j) q[j] = sim.home_action()[j];
  q = sim.solve_ik(Arm::kLeft, seated, q, 200);
  const std::array<double, 3> lifted = {seated.pos[0], seated.pos[1], seated.pos[2] + 0.10};
  const std::array<double, 3> safe = left_safe_position();
  RecoveryTrajectory traj;
  traj.control_rate_hz = c.control_rate_hz;
  const int lift_steps = static_cast<int>(std::lround(kLiftS * c.control_rate_hz));
  const int safe_steps = static_cast<int>(std::lround(kSafeS * c.control_rate_hz));
  const int hold_steps = static_cast<int>(std::lround(kHoldS * c.control_rate_hz));
  const auto add = [&](const std::array<double, 3>& from, const std::array<double, 3>& to,
                       int steps) {
    for (int k = 1; k <= steps; ++k) {
      const double s = min_jerk(static_cast<double>(k) / steps);
      Pose p = seated;
      for (int i = 0; i < 3; ++i) p.pos[i] = from[i] + s * (to[i] - from[i]);
      q = sim.solve_ik(Arm::kLeft, p, q, 6);
      ArmTarget w{};
      for (int j = 0; j < kArmJoints; ++j) w[j] = q[j];
      w[kArmJoints] = sim.home_action()[7];
      traj.waypoints.push_back(w);
    }
  };
  add(seated.pos, lifted, lift_steps);
  add(lifted, safe, safe_steps);
  add(safe, safe, hold_steps);
  return traj;
}

void save_recovery_trajectory(const std::string& path, const RecoveryTrajectory& trajectory) {
  Json names = Json::array();
  for (int i = 0; i <= kArmJoints; ++i) names.push_back(UnscrewSim::action_names()[i]);
  Json points = Json::array();
  for (const auto& w : trajectory.waypoints) {
    Json row = Json::array();
    for (float v : w) row.push_back(std::round(static_cast<double>(v) * 1e6) / 1e6);
    points.push_back(row);
  }
  write_json_atomic(path, Json{{"format", kFormat},
                               {"version", 1},
                               {"control_rate_hz", trajectory.control_rate_hz},
                               {"arm", "left"},
                               {"joints", names},
                               {"waypoints", points}});
}

RecoveryTrajectory load_recovery_trajectory(const std::string& path) {
  const Json j = load_json_file(path);
  if (!j.is_object() || j.value("format", "") != kFormat) {
    throw Error(path + ": format: expected \"" + std::string(kFormat) + "\", found " +
                (j.is_object() && j.contains("format") ? j["format"].dump() : "none"));
  }
  RecoveryTrajectory t;
  if (!j.contains("control_rate_hz") || !j["control_rate_hz"].is_number() ||
      !(j["control_rate_hz"].get<double>() > 0)) {
    throw Error(path + ": control_rate_hz: expected a positive number");
  }
  t.control_rate_hz = j["control_rate_hz"].get<double>();
  if (!j.contains("waypoints") || !j["waypoints"].is_array() || j["waypoints"].empty()) {
    throw Error(path + ": waypoints: expected a non-empty array of 8-value rows");
  }
  for (size_t k = 0; k < j["waypoints"].size(); ++k) {
    const Json& row = j["waypoints"][k];
    if (!row.is_array() || row.size() != kArmJoints + 1) {
      throw Error(path + ": waypoints[" + std::to_string(k) + "]: expected 8 numbers, found " +
                  row.dump());
    }
    ArmTarget w{};
    for (int i = 0; i <= kArmJoints; ++i) {
      if (!row[i].is_number()) {
        throw Error(path + ": waypoints[" + std::to_string(k) + "][" + std::to_string(i) +
                    "]: expected a number, found " + row[i].dump());
      }
      w[i] = row[i].get<float>();
    }
    t.waypoints.push_back(w);
  }
  return t;
}

RecoveryPlayer::RecoveryPlayer(const RecoveryTrajectory& trajectory, const Action& current)
    : trajectory_(trajectory), hold_(current) {
  CRAFT_DEMAND(!trajectory_.waypoints.empty(), "RecoveryPlayer: empty trajectory");
  for (int i = 0; i <= kArmJoints; ++i) offset_[i] = current[i] - trajectory_.waypoints[0][i];
}

Action RecoveryPlayer::next() {
  const size_t n = trajectory_.waypoints.size();
  const size_t k = std::min(index_, n - 1);
  const double fade_steps = std::max<double>(1.0, 0.5 * static_cast<double>(n));
  const double keep = 1.0 - min_jerk(static_cast<double>(k) / fade_steps);
  Action a = hold_;
  for (int i = 0; i <= kArmJoints; ++i) {
    a[i] = static_cast<float>(trajectory_.waypoints[k][i] + keep * offset_[i]);
  }
  if (index_ < n) ++index_;
  return a;
}

}  // namespace craft::sim
