#pragma once
// The pre-recorded recovery trajectory of the paper (Sec. 2.5): when failure is confirmed, the
// closed loop stops the policy and replays a trajectory that raises the driver arm to a safe
// pose, where the operator resets the torque. assets/recovery_left_arm.json holds it; it was
// recorded by record_recovery_trajectory() (`craft generate --record-recovery FILE`).
//
// The trajectory is runtime/recovery.h's (its file format, loader and player are there): 7
// joint targets in rad and the gripper opening in m, ALOHA order of the left arm.

#include <string>

#include "runtime/recovery.h"
#include "sim/sim_config.h"

namespace craft::sim {

/// Records the lift from the driver seated on a nominally placed screw to the safe pose, with the
/// same IK and timing as the scripted expert's insufficient-torque demonstrations: the left arm's
/// 7 joints and its gripper (ALOHA order), one row per control step.
runtime::RecoveryTrajectory record_recovery_trajectory(const SimConfig& config);
/// assets/recovery_left_arm.json of CRAFT's data (core/fs.h data_path).
std::string default_recovery_path();

}  // namespace craft::sim
