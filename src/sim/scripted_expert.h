#pragma once
// The scripted expert that records the demonstrations (ACT's scripted policies play this role in
// its sim tasks). It reads the simulator's ground truth (screw pose, screw out, clutch slipping),
// plans tool-frame waypoints with minimum-jerk timing and turns them into joint targets with
// damped-least-squares IK on MuJoCo Jacobians (UnscrewSim::solve_ik).
//
// Left arm: approach above the screw, align, engage (press the bit into the head, which starts
// the push-to-start driver), drive while following the screw's rise, lift. Sufficient torque: the
// screw comes out; the right arm grasps it by the head and places it in the tray. Insufficient
// torque: the clutch slips for a drawn span (failure vibration), then the left arm lifts to the
// safe pose and the episode ends without the screw.
//
// In closed loop (ExpertMode::kClosedLoop) the expert is the external policy of a runtime bundle
// and knows nothing of the clutch: it drives until the screw comes out (it sees the screw rise)
// or its drive time runs out. Detecting the failure is the runtime's job; after the recovery and
// the torque reset, restart() makes the expert try again from wherever the arm is.

#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "sim/unscrew_sim.h"

namespace craft::sim {

enum class ExpertMode : uint8_t {
  kDemonstration,  ///< reads the clutch's slip time to end insufficient demonstrations
  kClosedLoop,     ///< no clutch ground truth; drives until the screw is out or time runs out
};

class ScriptedExpert {
 public:
  /// Call right after sim.reset(); `seed` draws the expert's own timing and press depth.
  ScriptedExpert(const UnscrewSim& sim, uint64_t seed,
                 ExpertMode mode = ExpertMode::kDemonstration);

  /// Starts the left arm's attempt again from its current pose (after a recovery).
  void restart(const UnscrewSim& sim);

  /// The action for the next step, given the state after the last one: the expert's command,
  /// which demonstrations record.
  Action act(const UnscrewSim& sim);
  /// The action to apply after act(): act()'s command plus the demonstration perturbation
  /// (sim.demonstrations.perturbation_mm; none in closed loop).
  const Action& executed() const { return executed_; }
  /// The left arm has reached the safe pose and holds there (insufficient demonstrations).
  bool holding_safe_pose(double t_s) const { return left_phase_ == "safe" && left_.done(t_s); }

  const std::string& left_phase() const { return left_phase_; }
  const std::string& right_phase() const { return right_phase_; }

 private:
  struct Segment {
    std::array<double, 3> from{};
    std::array<double, 3> to{};
    double start_s = 0.0;
    double duration_s = 1.0;
    std::array<double, 3> at(double t_s) const;
    bool done(double t_s) const { return t_s >= start_s + duration_s; }
  };
  /// The right gripper's opening (m), min-jerk from `from` to `to` over [start_s, start_s +
  /// duration_s].
  struct GripperMove {
    double from = 0.03;
    double to = 0.03;
    double start_s = 0.0;
    double duration_s = 0.4;
    double at(double t_s) const;
  };
  void left_to(const std::string& phase, const std::array<double, 3>& to, double t_s,
               double duration_s);
  void right_to(const std::string& phase, const std::array<double, 3>& to, double t_s,
                double duration_s);
  /// Enters `phase`: the right arm holds still for `hold_s` while its gripper moves to `to_m`
  /// in `move_s`.
  void right_gripper_to(const std::string& phase, double to_m, double t_s, double move_s,
                        double hold_s);

  /// act()'s phases: each arm's state machine, then each arm's target one period ahead.
  void advance_left_phase(double t_s, const SimTruth& truth, const std::array<double, 3>& head);
  void advance_right_phase(double t_s, const std::array<double, 3>& head,
                           const std::array<double, 3>& tray);
  Pose left_target_at(const UnscrewSim& sim, double t_s, double dt_s,
                      const std::array<double, 3>& head);
  Pose right_target_at(double t_s, double dt_s, const std::array<double, 3>& head);

  /// Sets executed_ to act()'s command with the arms' targets offset (DemonstrationConfig, and
  /// the seat loss's press).
  void perturb(const UnscrewSim& sim, double t_s, double dt_s, Pose left_target, Pose right_target);
  /// How much deeper than the drive depth the seat loss presses at t_s (SeatLossConfig); 0
  /// outside its span, which is set at the first drive and not repeated after a restart.
  double seat_loss_press_m(double t_s) const;

  ExpertMode mode_ = ExpertMode::kDemonstration;
  Segment left_;
  Segment right_;
  std::string left_phase_ = "hold";
  std::string right_phase_ = "wait";
  std::array<float, kArmJoints> q_left_{};
  std::array<float, kArmJoints> q_right_{};
  double gripper_right_ = 0.03;
  GripperMove gripper_move_;
  double gripper_left_ = 0.0125;
  double approach_s_ = 1.6;
  double press_m_ = 0.005;
  double slip_span_s_ = 2.0;
  double max_drive_s_ = 8.0;
  double drive_start_s_ = 0.0;  ///< the engage's start: the drive's time limit counts from here
  double released_at_s_ = -1.0;
  double release_dwell_s_ =
      0.1;  ///< closed loop: 0.1 s; demonstrations: sim.demonstrations.release_dwell_s
  double grasp_settle_s_ =
      0.0;  ///< closed loop: 0; demonstrations: sim.demonstrations.grasp_settle_s
  double grasp_offset_m_ =
      0.0;  ///< closed loop: 0; demonstrations: sim.demonstrations.grasp_offset_mm
  double slip_at_drive_start_s_ = 0.0;
  std::array<double, 3> grasp_{};
  double perturbation_m_ = 0.0;
  double perturbation_tau_s_ = 0.3;
  std::mt19937_64 perturbation_rng_;
  double drive_perturbation_m_ = 0.0;
  double drive_phase_start_s_ = 0.0;  ///< the engage's end: the drive noise fades in from here
  /// Unit-variance Ornstein-Uhlenbeck processes, x and y, that each arm's executed target is
  /// offset by (times the phase's amplitude).
  std::array<double, 2> left_unit_{};
  std::array<double, 2> right_unit_{};
  /// The offset the plant followed last step: the lateral correction must not undo it.
  std::array<double, 2> left_applied_{};
  std::array<float, kArmJoints> q_left_executed_{};
  std::array<float, kArmJoints> q_right_executed_{};
  Action executed_{};
  /// Integral correction of the bit's lateral offset from the head (the arm yields under the
  /// press force, as a real arm's joint servos do).
  std::array<double, 2> lateral_fix_{};
  std::array<double, 2> right_fix_{};
  bool seat_loss_ = false;  ///< this episode has one (SeatLossConfig::probability)
  double seat_loss_delay_s_ = 0.0;
  double seat_loss_span_s_ = 0.0;
  double seat_loss_press_m_ = 0.0;
  double seat_loss_from_s_ = -1.0;  ///< the span's start; -1 until the first drive
};

/// The left arm's safe pose (bit tip position) that both the insufficient demonstrations and the
/// recovery trajectory end at.
std::array<double, 3> left_safe_position();

}  // namespace craft::sim
