#pragma once
// The recovery trajectory the closed loop replays on a confirmed failure (paper Sec. 2.5,
// step 6): joint targets per control step for one arm, stored as JSON
// {"format": "craft-recovery-trajectory", "version": 1, "control_rate_hz", "arm",
//  "joints": [names], "waypoints": [[values] per control step]}
// (the simulator records it: `craft generate --record-recovery FILE`). The one recovery type:
// the simulator records it, export checks it, and the runtime and the simulator's tests replay it.

#include <cstdint>
#include <string>
#include <vector>

namespace craft::runtime {

inline constexpr const char* kRecoveryFormat = "craft-recovery-trajectory";

struct RecoveryTrajectory {
  double control_rate_hz = 50.0;
  std::string arm = "left";
  std::vector<std::string> joints;            ///< names of the replayed action dims
  int64_t first_action_index = 0;             ///< where those dims start in the action vector
  std::vector<std::vector<float>> waypoints;  ///< [K][joints.size()]
  int64_t width() const { return static_cast<int64_t>(joints.size()); }
};

/// Error naming the file and field when it is not a recovery trajectory. "arm": "left"
/// replays action dims [0, J), "right" dims [action_dim / 2, action_dim / 2 + J).
RecoveryTrajectory load_recovery_trajectory(const std::string& path, int64_t action_dim);

/// Writes `trajectory` atomically in the format above, values rounded to 1e-6.
void save_recovery_trajectory(const std::string& path, const RecoveryTrajectory& trajectory);

/// Replays a trajectory from wherever the arm is commanded now: the offset between the current
/// command and the first waypoint fades out (minimum jerk) over the first half, so the replay
/// starts without a jump and ends exactly at the safe pose; the other dims hold their command.
/// Buffers are sized once; start() and next() do not allocate.
class RecoveryPlayer {
 public:
  RecoveryPlayer() = default;
  RecoveryPlayer(const RecoveryTrajectory* trajectory, int64_t action_dim);
  /// Begins a replay from `current_action` [action_dim].
  void start(const float* current_action);
  bool active() const { return active_; }
  bool done() const { return index_ >= waypoint_count(); }
  /// Writes the next command into `action` [action_dim]; after the end it repeats the last.
  void next(float* action);

 private:
  size_t waypoint_count() const { return trajectory_ ? trajectory_->waypoints.size() : 0; }
  const RecoveryTrajectory* trajectory_ = nullptr;
  std::vector<float> hold_;
  std::vector<float> offset_;
  size_t index_ = 0;
  bool active_ = false;
};

}  // namespace craft::runtime
