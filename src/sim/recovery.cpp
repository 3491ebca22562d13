#include "sim/recovery.h"

#include <algorithm>
#include <cmath>

#include "core/fs.h"
#include "sim/scripted_expert.h"

namespace craft::sim {
namespace {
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

runtime::RecoveryTrajectory record_recovery_trajectory(const SimConfig& config) {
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
  runtime::RecoveryTrajectory traj;
  traj.control_rate_hz = c.control_rate_hz;
  traj.description =
      "the unscrew simulator's lift of the driver arm from the seated screw to its safe pose";
  for (int i = 0; i <= kArmJoints; ++i) traj.joints.push_back(UnscrewSim::action_names()[i]);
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
      std::vector<float> w(q.begin(), q.end());
      w.push_back(sim.home_action()[kArmJoints]);  // the gripper stays as it is
      traj.waypoints.push_back(std::move(w));
    }
  };
  add(seated.pos, lifted, lift_steps);
  add(lifted, safe, safe_steps);
  add(safe, safe, hold_steps);
  return traj;
}

}  // namespace craft::sim
