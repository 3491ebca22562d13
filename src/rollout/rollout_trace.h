#pragma once
// What a closed-loop rollout records (rollout/closed_loop.h writes it, the timeline and the
// summaries read it): every control step as the runtime saw it, the camera frames the timeline
// shows, and what happened to the bit and the screw.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/ndarray.h"
#include "domain/episode.h"
#include "rollout/fault_injection.h"
#include "rollout/perception_scores.h"
#include "sim/unscrew_sim.h"

namespace craft::rollout {

/// One control step as the runtime saw it.
struct StepTrace {
  double t_s = 0.0;
  uint8_t mode = 0;  ///< runtime::Mode
  uint8_t z = 0;     ///< confirmed affordance
  std::array<float, kNumAffordances> probabilities{};
  std::array<float, kNumAffordances> smoothed{};
  uint8_t label = 0;  ///< the simulator's ground-truth affordance
  uint32_t flags = 0;
  float latency_ms = 0.0f;
  float perception_ms = 0.0f;
  float policy_ms = 0.0f;
  bool sufficient = true;  ///< the driver's torque setting at this step
};

struct CameraFrame {
  double t_s = 0.0;
  NdArray<uint8_t> rgb;  ///< [H, W, 3]
};

/// The bit left the recess while the screw was still in its thread.
struct SeatLoss {
  double t_s = 0.0;
  double screw_rise_mm = 0.0;
  sim::BitGeometry bit;              ///< at the first unseated step
  std::vector<std::string> reasons;  ///< sim::unseated_reasons(bit)
};

/// The right gripper was commanded shut (past half-way) with the screw out of its thread.
struct GraspAttempt {
  double t_s = 0.0;
  /// Right TCP minus the loose screw's head top, world frame: x is the fingers' closing axis.
  std::array<double, 3> tcp_from_head_mm{};
  /// The head top now minus where it was when the screw came out, world frame: how far the
  /// loose screw was moved (by the bit, the fingers, or its fall) before this close.
  std::array<double, 3> head_moved_mm{};
  /// The screw's axis from the vertical at the close: fingers that shut on a tilted head hold
  /// it by its rim.
  double head_tilt_deg = 0.0;
};

/// What happened to the screw after the fingers lifted it: a task that fails with the screw
/// lifted says here whether it dropped out of the shut fingers or was let go off the tray.
/// Positions are the head top minus the tray's centre, world frame.
struct CarryTrace {
  std::optional<double> lifted_s;     ///< the loose screw first 20 mm above where it came out
  double lifted_head_tilt_deg = 0.0;  ///< the screw's axis from the vertical then
  /// The head top first got farther from the point between the fingers than the screw is long
  /// (30 mm), with the fingers still commanded shut and higher than a screw set down in the
  /// tray: the screw dropped out.
  std::optional<double> dropped_s;
  std::array<double, 3> dropped_head_from_tray_mm{};
  /// The widest right-finger command (opening, mm) while the screw was carried, from the lift to
  /// the drop or the set-down: a command that creeps open from the expert's 2 mm grips the
  /// 16 mm head with less force.
  double widest_grip_command_mm = 0.0;
  /// The right TCP's fastest speed and largest acceleration over the same span, from its
  /// positions at the control rate: how hard the carry shook the screw.
  double peak_tcp_speed_mm_s = 0.0;
  double peak_tcp_accel_m_s2 = 0.0;
  /// The previous step's TCP position and velocity in the span, for the differences (none at
  /// the span's first step, and no velocity at its second).
  std::optional<std::array<double, 3>> last_tcp_m;
  std::optional<std::array<double, 3>> last_tcp_velocity_m_s;
  std::optional<double> opened_s;  ///< the fingers' first opening after the lift
  std::array<double, 3> opened_head_from_tray_mm{};
};

/// What one rollout ended as: the record summary.json lists per rollout.
struct RolloutRecord {
  int64_t index = 0;
  uint64_t seed = 0;
  sim::EpisodeRandomization randomization;
  bool success = false;
  bool screw_out = false;
  double seated_s = 0.0;           ///< time the bit sat in the recess
  double skating_s = 0.0;          ///< time the bit skated on the head (sim::ClutchState)
  double max_screw_rise_mm = 0.0;  ///< how far the screw came up its thread
  /// Closest the bit tip came to the screw axis while within 5 mm of the head top; NaN when it
  /// never got that low. Says whether a learned policy that never seats is off by a little or
  /// by a lot.
  double closest_bit_offset_mm = std::numeric_limits<double>::quiet_NaN();
  /// The first few seat losses (a drive that ends before the screw is out says why here).
  std::vector<SeatLoss> seat_losses;
  /// The first few closes of the right gripper on the loose screw, and how high the screw got
  /// above the height it came out at: a task that fails after the screw is out says why here.
  std::vector<GraspAttempt> grasps;
  double loose_screw_lift_mm = 0.0;
  CarryTrace carry;
  std::array<double, 3> screw_end_from_tray_mm{};  ///< the head top at the end, from the tray
  int64_t recoveries = 0;
  std::vector<double> recovery_starts_s;  ///< when each recovery started
  int64_t false_alarms = 0;
  int64_t torque_resets = 0;
  int64_t deadline_misses = 0;
  int64_t sensor_fault_steps = 0;    ///< steps the runtime flagged a sensor fault at
  int64_t safety_limited_steps = 0;  ///< commands the safety limits clamped or held
  int64_t unsafe_plan_steps = 0;     ///< steps whose planned chunk left the limits
  double duration_s = 0.0;
  std::optional<FaultRecord> fault;  ///< with --fault, once the rollout reached its onset
  PerceptionScores perception;       ///< the estimator against the plant's truth, every step
  std::string timeline;              ///< the timeline PNG, "" when none was drawn
  std::string video;                 ///< the MP4, "" when none was written
};

/// The record's JSON in summary.json.
Json to_json(const RolloutRecord& record);
/// `v`, or null when there is none (a measurement the rollout never reached).
Json json_or_null(const std::optional<double>& v);

/// A rollout as it runs: its record, the state that tracks the plant from step to step, and
/// what the timeline and the video show.
struct RolloutTrace : RolloutRecord {
  bool seated_last_step = false;
  /// The head top when the screw came out of its thread.
  std::optional<std::array<double, 3>> released_head_m;
  bool right_closed_last_step = false;
  std::vector<StepTrace> steps;
  /// The tactile stream, step times and labels in the episode format, so that the pictures
  /// come from the same transform code as training.
  Episode episode;
  std::vector<CameraFrame> frames;
};

}  // namespace craft::rollout
