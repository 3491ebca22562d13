#pragma once
// The pre-recorded recovery trajectory of the paper (Sec. 2.5): when failure is confirmed, the
// closed loop stops the policy and replays a trajectory that raises the driver arm to a safe
// pose, where the operator resets the torque. assets/recovery_left_arm.json holds it; it was
// recorded by record_recovery_trajectory() (`craft generate --record-recovery FILE`).
//
// File: {"format": "craft-recovery-trajectory", "version": 1, "control_rate_hz": 50,
//        "arm": "left", "joints": [8 names], "waypoints": [[8 values] per control step]}
// (7 joint targets in rad and the gripper opening in m, ALOHA order of the left arm).

#include <array>
#include <string>
#include <vector>

#include "sim/sim_config.h"
#include "sim/unscrew_sim.h"

namespace craft::sim {

using ArmTarget = std::array<float, kArmJoints + 1>;

struct RecoveryTrajectory {
  double control_rate_hz = 50.0;
  std::vector<ArmTarget> waypoints;  ///< left arm targets, one per control step
};

/// Records the lift from the driver seated on a nominally placed screw to the safe pose, with the
/// same IK and timing as the scripted expert's insufficient-torque demonstrations.
RecoveryTrajectory record_recovery_trajectory(const SimConfig& config);
void save_recovery_trajectory(const std::string& path, const RecoveryTrajectory& trajectory);
/// Error naming the file and field when it is not a recovery trajectory.
RecoveryTrajectory load_recovery_trajectory(const std::string& path);
/// assets/recovery_left_arm.json of the source tree.
std::string default_recovery_path();

/// Replays a trajectory from wherever the arm is: the offset between the current left-arm target
/// and the first waypoint fades out over the first half, so the replay starts without a jump and
/// ends exactly at the safe pose. The right arm holds its current target.
class RecoveryPlayer {
 public:
  RecoveryPlayer(const RecoveryTrajectory& trajectory, const Action& current);
  bool done() const { return index_ >= trajectory_.waypoints.size(); }
  /// The next action; after the end it keeps returning the last one.
  Action next();

 private:
  RecoveryTrajectory trajectory_;
  Action hold_;
  ArmTarget offset_{};
  size_t index_ = 0;
};

}  // namespace craft::sim
