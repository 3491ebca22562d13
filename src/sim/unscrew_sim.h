#pragma once
// The MuJoCo unscrew simulator: the plant that stands in for the paper's dual-arm robot.
//
// Step it with 16-dim joint-position actions in ALOHA order (left 7 joints, left gripper, right
// 7 joints, right gripper; joints in rad, grippers as finger opening in m). Each step advances
// the physics by 1 / control_rate_hz, renders the cameras and returns the tactile samples taken
// since the previous step. MuJoCo and EGL stay behind the pimpl: this header is free of both.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/ndarray.h"
#include "datasets/episode.h"
#include "sim/driver_model.h"
#include "sim/sim_config.h"

namespace craft::sim {

inline constexpr int kActionDim = 16;
inline constexpr int kArmJoints = 7;
/// The right gripper's column in actions and qpos (after the left arm, its gripper and the
/// right arm).
inline constexpr int kRightGripperIndex = 2 * kArmJoints + 1;
using Action = std::array<float, kActionDim>;

const char* torque_condition_name(TorqueCondition condition);
/// "sufficient" or "insufficient"; UsageError otherwise (names `what`).
TorqueCondition parse_torque_condition(const std::string& text, const std::string& what);

enum class Arm : uint8_t { kLeft = 0, kRight = 1 };

/// A world-frame pose: position (m) and rotation matrix (row-major, columns are the frame axes).
struct Pose {
  std::array<double, 3> pos{};
  std::array<double, 9> rot{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// What one step returns.
struct Observation {
  double t_s = 0.0;
  std::array<float, kActionDim> qpos{};
  std::array<float, kActionDim> qvel{};
  std::map<std::string, NdArray<uint8_t>> images;  ///< camera -> [H, W, 3] RGB (when rendering)
  /// [n, S, M] field magnitudes or [n, S, M, 3] field vectors, µT (sim_tactile_geometry of
  /// sim.tactile): the samples since the previous step.
  std::vector<float> tactile;
  std::vector<double> tactile_t;  ///< [n] s, same clock as t_s
};

/// The per-episode draws of reset() (recorded in dataset.json and the rollout summary).
struct EpisodeRandomization {
  uint64_t seed = 0;
  TorqueCondition condition = TorqueCondition::kSufficient;
  double breakaway_nm = 0.0;
  double clutch_nm = 0.0;
  double running_nm = 0.0;
  double motor_rpm = 0.0;
  double friction_scale = 1.0;
  std::array<double, 2> screw_offset_mm{};
  double screw_yaw_deg = 0.0;
  double light_scale = 1.0;
};

/// Ground truth of the last step.
/// Where the bit tip is relative to the screw head: what `seated` is decided from.
struct BitGeometry {
  bool head_contact = false;  ///< the bit touches the head
  double lateral_m = 0.0;     ///< tip distance from the screw axis
  double along_m = 0.0;       ///< tip height above the head top, along the screw axis
  double tilt_deg = 0.0;      ///< angle between the bit and the screw axis
};

/// Which of the seat's conditions `bit` fails ("no head contact", "off the axis", "above the
/// recess", "below the recess", "tilted"); empty when the bit is seated.
std::vector<std::string> unseated_reasons(const BitGeometry& bit);

struct SimTruth {
  ClutchState clutch = ClutchState::kOff;
  bool seated = false;   ///< bit tip in the head recess
  BitGeometry bit;       ///< at the end of the last physics step
  bool engaged = false;  ///< seated and the driver running
  bool screw_loose = false;
  bool screw_released = false;
  double screw_rise_m = 0.0;
  double bit_axial_n = 0.0;
  Affordance label = Affordance::kNoContact;
  double clutch_slip_s = 0.0;  ///< total time spent slipping this episode
  double skating_s = 0.0;      ///< total time the bit skated on the head this episode
  /// A skate has just lasted long enough to be a failure (this step's label is failure): the
  /// labels of this many steps before this one, which ended in it while it was young, are
  /// failure too (docs/simulator.md, "Labels"). 0 at every other step.
  int64_t relabel_failure_steps = 0;
};

class UnscrewSim {
 public:
  explicit UnscrewSim(const SimConfig& config);
  ~UnscrewSim();
  UnscrewSim(const UnscrewSim&) = delete;
  UnscrewSim& operator=(const UnscrewSim&) = delete;

  /// Starts an episode: draws the randomisation from `seed`, puts the arms at home with the
  /// driver gripped, and returns the observation at t = 0.
  const Observation& reset(uint64_t seed, TorqueCondition condition);
  /// Applies `action` for one control period.
  const Observation& step(const Action& action);

  /// The simulated operator resets the driver's torque (draws a new setting in `condition`).
  void set_torque_condition(TorqueCondition condition);

  /// Screw out of its thread and resting inside the tray.
  bool task_success() const;
  bool screw_out() const;
  bool screw_in_place() const;

  const SimTruth& truth() const { return truth_; }
  const EpisodeRandomization& randomization() const { return randomization_; }
  const Observation& observation() const { return observation_; }
  const SimConfig& config() const { return config_; }
  double time_s() const;
  int64_t step_index() const { return step_index_; }

  /// The home action (arms up, left gripper closed on the driver, right gripper open).
  const Action& home_action() const;
  /// Tool frame of an arm: the bit tip (left) or the point between the fingers (right).
  Pose tcp_pose(Arm arm) const;
  /// Screw frame: origin at the head top centre, z along the screw axis.
  Pose screw_head_pose() const;
  std::array<double, 3> tray_center() const;
  /// Damped-least-squares IK on MuJoCo Jacobians for one arm's 7 joints, starting at `seed`.
  std::array<float, kArmJoints> solve_ik(Arm arm, const Pose& target,
                                         const std::array<float, kArmJoints>& seed,
                                         int iterations = 4) const;
  /// The joint names of action dimensions, in ALOHA order.
  static const std::vector<std::string>& action_names();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SimConfig config_;
  Observation observation_;
  SimTruth truth_;
  EpisodeRandomization randomization_;
  int64_t step_index_ = 0;
  int64_t young_skate_steps_ = 0;  ///< steps that ended in the present, young skate
};

/// Per-episode seeds derived from a base seed (splitmix64): independent of worker count.
uint64_t derive_seed(uint64_t base_seed, uint64_t index);

}  // namespace craft::sim
