#pragma once
// The recovery the closed loop runs on a confirmed failure (paper Sec. 2.5, step 6): a
// trajectory of joint targets per control step over named joints of the robot, stored as JSON
// {"format": "craft-recovery-trajectory", "version": 2, "control_rate_hz",
//  "joints": [names], "waypoints": [[values] per control step], "description"}
// (`craft recovery` cuts one from a recorded episode; a hand-written file of the same form
// works too). The joints are matched to the bundle's action entries by name. Version 1 files
// also held "arm" (which half of the action vector they drove); it is ignored: names decide.

#include <cstdint>
#include <string>
#include <vector>

namespace craft::runtime {

inline constexpr const char* kRecoveryFormat = "craft-recovery-trajectory";
inline constexpr int kRecoveryFormatVersion = 2;

struct RecoveryTrajectory {
  double control_rate_hz = 50.0;
  std::vector<std::string> joints;            ///< names of the replayed action entries
  std::vector<std::vector<float>> waypoints;  ///< [K][joints.size()]
  std::string description;                    ///< where it came from (free text)
  int64_t width() const { return static_cast<int64_t>(joints.size()); }
};

/// Error naming the file and field when it is not a recovery trajectory.
RecoveryTrajectory load_recovery_trajectory(const std::string& path);

/// Writes `trajectory` atomically in the format above, values rounded to 1e-6.
void save_recovery_trajectory(const std::string& path, const RecoveryTrajectory& trajectory);

/// Where each of the trajectory's joints is in `action_names` (the bundle's action entries).
/// Error "<source>: joints: expected names of the bundle's actions (...), found '<name>'".
std::vector<int64_t> recovery_action_indices(const RecoveryTrajectory& trajectory,
                                             const std::vector<std::string>& action_names,
                                             const std::string& source);

/// Replays a trajectory from wherever the arm is commanded now: the offset between the current
/// command and the first waypoint fades out (minimum jerk) over the first half, so the replay
/// starts without a jump and ends exactly at the safe pose; the other dims hold their command.
/// Buffers are sized once; start() and next() do not allocate.
class RecoveryPlayer {
 public:
  RecoveryPlayer() = default;
  /// `indices`: the action entry of each of the trajectory's joints (recovery_action_indices).
  RecoveryPlayer(const RecoveryTrajectory* trajectory, std::vector<int64_t> indices,
                 int64_t action_dim);
  /// Begins a replay from `current_action` [action_dim].
  void start(const float* current_action);
  bool active() const { return active_; }
  bool done() const { return index_ >= waypoint_count(); }
  /// Writes the next command into `action` [action_dim]; after the end it repeats the last.
  void next(float* action);

 private:
  size_t waypoint_count() const { return trajectory_ ? trajectory_->waypoints.size() : 0; }
  const RecoveryTrajectory* trajectory_ = nullptr;
  std::vector<int64_t> indices_;
  std::vector<float> hold_;
  std::vector<float> offset_;
  size_t index_ = 0;
  bool active_ = false;
};

}  // namespace craft::runtime
