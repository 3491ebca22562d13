#include "sim/scripted_expert.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace craft::sim {
namespace {

const Pose& tool_down(Arm arm) {
  static const Pose left = [] {
    Pose p;
    p.rot = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
    return p;
  }();
  static const Pose right = [] {
    Pose p;
    p.rot = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    return p;
  }();
  return arm == Arm::kLeft ? left : right;
}

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

constexpr double kAbove_m = 0.06;  // approach height over the head
constexpr double kNear_m = 0.012;  // align height before the final descent
constexpr double kLift_m = 0.10;
constexpr double kHeadHalf_m = 0.003;        // head top to head centre
constexpr double kShankBelowHead_m = 0.025;  // head centre to shank tip
constexpr double kRightOpen_m = 0.03;
constexpr double kRightClosed_m = 0.002;
constexpr double kStartHold_s = 0.02;  // one control period

}  // namespace

std::array<double, 3> left_safe_position() {
  return {-0.16, 0.07, 0.30};
}

std::array<double, 3> ScriptedExpert::Segment::at(double t_s) const {
  const double s = min_jerk((t_s - start_s) / duration_s);
  return {from[0] + s * (to[0] - from[0]), from[1] + s * (to[1] - from[1]),
          from[2] + s * (to[2] - from[2])};
}

ScriptedExpert::ScriptedExpert(const UnscrewSim& sim, uint64_t seed, ExpertMode mode)
    : mode_(mode) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  approach_s_ = 1.4 + 0.4 * uni(rng);
  press_m_ = 0.004 + 0.002 * uni(rng);
  const Range& span = sim.config().slip_span_s;
  slip_span_s_ = span.lo + (span.hi - span.lo) * uni(rng);
  const Action& home = sim.home_action();
  for (int j = 0; j < kArmJoints; ++j) {
    q_left_[j] = home[j];
    q_right_[j] = home[8 + j];
  }
  if (mode == ExpertMode::kDemonstration) {
    perturbation_m_ = 1e-3 * sim.config().demonstrations.perturbation_mm;
    drive_perturbation_m_ = 1e-3 * sim.config().demonstrations.drive_perturbation_mm;
    perturbation_tau_s_ = sim.config().demonstrations.perturbation_tau_s;
    release_dwell_s_ = sim.config().demonstrations.release_dwell_s;
    grasp_settle_s_ = sim.config().demonstrations.grasp_settle_s;
    grasp_offset_m_ = 1e-3 * sim.config().demonstrations.grasp_offset_mm;
  }
  perturbation_rng_.seed(derive_seed(seed, 3));
  std::mt19937_64 loss_rng(derive_seed(seed, 5));
  const SeatLossConfig& loss = sim.config().seat_loss;
  seat_loss_ = uni(loss_rng) < loss.probability;
  seat_loss_delay_s_ = 0.2 + 0.4 * uni(loss_rng);
  seat_loss_span_s_ = loss.span_s.lo + (loss.span_s.hi - loss.span_s.lo) * uni(loss_rng);
  seat_loss_press_m_ = 1e-3 * loss.press_mm;
  q_left_executed_ = q_left_;
  q_right_executed_ = q_right_;
  gripper_left_ = home[7];
  gripper_right_ = home[15];
  const auto left_now = sim.tcp_pose(Arm::kLeft).pos;
  const auto right_now = sim.tcp_pose(Arm::kRight).pos;
  // The left arm sets off at once: a random hold at the home pose would teach a policy a start
  // that nothing in its observations tells (it sees the same frames for the whole hold).
  left_ = {left_now, left_now, 0.0, kStartHold_s};
  right_ = {right_now, right_now, 0.0, 1.0};
}

void ScriptedExpert::restart(const UnscrewSim& sim) {
  const auto now = sim.tcp_pose(Arm::kLeft).pos;
  left_ = {now, now, sim.time_s(), 0.3};
  left_phase_ = "hold";
  released_at_s_ = -1.0;
  left_applied_ = {};
  lateral_fix_ = {};
  // The recovery moved the arm without the expert: seed the IK from where the joints are.
  const auto& qpos = sim.observation().qpos;
  for (int j = 0; j < kArmJoints; ++j) q_left_[j] = qpos[j];
  q_left_executed_ = q_left_;
}

double ScriptedExpert::GripperMove::at(double t_s) const {
  const double s = min_jerk((t_s - start_s) / duration_s);
  return from + s * (to - from);
}

void ScriptedExpert::left_to(const std::string& phase, const std::array<double, 3>& to, double t_s,
                             double duration_s) {
  left_ = {left_.at(t_s), to, t_s, duration_s};
  left_phase_ = phase;
}

void ScriptedExpert::right_to(const std::string& phase, const std::array<double, 3>& to, double t_s,
                              double duration_s) {
  right_ = {right_.at(t_s), to, t_s, duration_s};
  right_phase_ = phase;
}

void ScriptedExpert::right_gripper_to(const std::string& phase, double to_m, double t_s,
                                      double move_s, double hold_s) {
  right_phase_ = phase;
  gripper_move_ = {gripper_right_, to_m, t_s, move_s};
  right_ = {right_.at(t_s), right_.at(t_s), t_s, hold_s};
}

void ScriptedExpert::advance_left_phase(double t_s, const SimTruth& truth,
                                        const std::array<double, 3>& head) {
  const auto above = [&](double dz) {
    return std::array<double, 3>{head[0], head[1], head[2] + dz};
  };
  if (left_phase_ == "hold" && left_.done(t_s)) {
    left_to("approach", above(kAbove_m), t_s, approach_s_);
  } else if (left_phase_ == "approach" && left_.done(t_s)) {
    left_to("align", above(kNear_m), t_s, 0.6);
  } else if (left_phase_ == "align" && left_.done(t_s)) {
    left_to("engage", above(-press_m_), t_s, 0.5);
    drive_start_s_ = t_s;
    slip_at_drive_start_s_ = truth.clutch_slip_s;
  } else if (left_phase_ == "engage" || left_phase_ == "drive") {
    if (left_phase_ == "engage" && left_.done(t_s)) {
      left_phase_ = "drive";
      drive_phase_start_s_ = t_s;
      if (seat_loss_ && seat_loss_from_s_ < 0.0) seat_loss_from_s_ = t_s + seat_loss_delay_s_;
    }
    if (left_phase_ == "drive") left_ = {above(-press_m_), above(-press_m_), t_s, 1e-3};
    if (truth.screw_released && released_at_s_ < 0.0) released_at_s_ = t_s;
    const bool out_and_settled = released_at_s_ >= 0.0 && t_s - released_at_s_ > release_dwell_s_;
    const bool slipped_enough = mode_ == ExpertMode::kDemonstration &&
                                truth.clutch_slip_s - slip_at_drive_start_s_ >= slip_span_s_;
    const bool timed_out = t_s - drive_start_s_ > max_drive_s_;
    if (out_and_settled || slipped_enough || timed_out) {
      left_to("lift", above(kLift_m), t_s, 0.8);
    }
  } else if (left_phase_ == "lift" && left_.done(t_s)) {
    if (truth.screw_released) {
      left_to("park", {-0.24, 0.12, 0.26}, t_s, 1.0);
    } else {
      left_to("safe", left_safe_position(), t_s, 1.0);
    }
  }
}

void ScriptedExpert::advance_right_phase(double t_s, const std::array<double, 3>& head,
                                         const std::array<double, 3>& tray) {
  if (right_phase_ == "wait" && (left_phase_ == "park")) {
    grasp_ = {head[0], head[1], head[2] - kHeadHalf_m + 0.002};
    right_to("approach", {grasp_[0], grasp_[1], grasp_[2] + kAbove_m}, t_s, 1.4);
  } else if (right_phase_ == "approach" && right_.done(t_s)) {
    right_to("descend", grasp_, t_s, 0.7);
  } else if (right_phase_ == "descend" && right_.done(t_s) && grasp_settle_s_ > 0.0) {
    right_phase_ = "settle";
    right_ = {right_.at(t_s), right_.at(t_s), t_s, grasp_settle_s_};
  } else if ((right_phase_ == "descend" || right_phase_ == "settle") && right_.done(t_s)) {
    right_gripper_to("close", kRightClosed_m, t_s, 0.4, 0.6);
  } else if (right_phase_ == "close" && right_.done(t_s)) {
    right_to("lift", {grasp_[0], grasp_[1], grasp_[2] + 0.07}, t_s, 0.8);
  } else if (right_phase_ == "lift" && right_.done(t_s)) {
    const double place_z = tray[2] + 0.008 + kShankBelowHead_m + 0.002;
    right_to("transport", {tray[0], tray[1], place_z + 0.04}, t_s, 1.4);
  } else if (right_phase_ == "transport" && right_.done(t_s)) {
    const double place_z = tray[2] + 0.008 + kShankBelowHead_m + 0.002;
    right_to("lower", {tray[0], tray[1], place_z}, t_s, 0.6);
  } else if (right_phase_ == "lower" && right_.done(t_s)) {
    right_gripper_to("open", kRightOpen_m, t_s, 0.3, 0.4);
  } else if (right_phase_ == "open" && right_.done(t_s)) {
    const auto p = right_.at(t_s);
    right_to("retreat", {p[0], p[1], p[2] + 0.08}, t_s, 0.7);
  }
  if (right_phase_ == "close" || right_phase_ == "open") {
    gripper_right_ = gripper_move_.at(t_s);
  }
}

Pose ScriptedExpert::left_target_at(const UnscrewSim& sim, double t_s, double dt_s,
                                    const std::array<double, 3>& head) {
  const bool at_screw = left_phase_ == "align" || left_phase_ == "engage" || left_phase_ == "drive";
  const auto tcp = sim.tcp_pose(Arm::kLeft).pos;
  for (int i = 0; i < 2; ++i) {
    if (at_screw) {
      const double error = head[i] - (tcp[i] - left_applied_[i]);
      lateral_fix_[i] = std::clamp(lateral_fix_[i] + 0.3 * error, -0.01, 0.01);
    } else {
      lateral_fix_[i] *= 0.9;
    }
  }
  Pose left_target = tool_down(Arm::kLeft);
  left_target.pos = left_.at(t_s + dt_s);
  for (int i = 0; i < 2; ++i) left_target.pos[i] += lateral_fix_[i];
  if (mode_ == ExpertMode::kClosedLoop) left_target.pos[2] -= seat_loss_press_m(t_s + dt_s);
  return left_target;
}

double ScriptedExpert::seat_loss_press_m(double t_s) const {
  if (seat_loss_from_s_ < 0.0 || left_phase_ != "drive") return 0.0;
  const double into_s = t_s - seat_loss_from_s_;
  if (into_s < 0.0 || into_s > seat_loss_span_s_) return 0.0;
  // Eased in and out over 0.1 s, as an arm that leans in and backs off.
  constexpr double kEase_s = 0.1;
  const double ease =
      std::min(min_jerk(into_s / kEase_s), min_jerk((seat_loss_span_s_ - into_s) / kEase_s));
  return seat_loss_press_m_ * ease;
}

Pose ScriptedExpert::right_target_at(double t_s, double dt_s, const std::array<double, 3>& head) {
  // The right arm homes in on where the loose screw actually stands until its fingers close.
  const bool tracking =
      right_phase_ == "approach" || right_phase_ == "descend" || right_phase_ == "settle";
  for (int i = 0; i < 2; ++i) {
    if (tracking) {
      right_fix_[i] += 0.3 * ((head[i] - grasp_[i]) - right_fix_[i]);
    } else if (right_phase_ == "transport" || right_phase_ == "retreat") {
      right_fix_[i] *= 0.95;
    }
  }
  Pose right_target = tool_down(Arm::kRight);
  right_target.pos = right_.at(t_s + dt_s);
  for (int i = 0; i < 2; ++i) right_target.pos[i] += right_fix_[i];
  // The tracking above aims at the head, so the offset goes on top of it, faded in over the
  // approach so that the target does not jump.
  if (right_phase_ == "approach") {
    right_target.pos[0] +=
        grasp_offset_m_ * min_jerk((t_s + dt_s - right_.start_s) / right_.duration_s);
  } else if (right_phase_ != "wait") {
    right_target.pos[0] += grasp_offset_m_;
  }
  return right_target;
}

Action ScriptedExpert::act(const UnscrewSim& sim) {
  const double t = sim.time_s();
  const auto head = sim.screw_head_pose().pos;
  // Left arm: driver.
  advance_left_phase(t, sim.truth(), head);
  // Right arm: take the loose screw to the tray.
  advance_right_phase(t, head, sim.tray_center());

  // Look one control period ahead: the position loop lags the target by about that much.
  const double dt = 1.0 / sim.config().control_rate_hz;
  const Pose left_target = left_target_at(sim, t, dt, head);
  const Pose right_target = right_target_at(t, dt, head);
  q_left_ = sim.solve_ik(Arm::kLeft, left_target, q_left_, 3);
  q_right_ = sim.solve_ik(Arm::kRight, right_target, q_right_, 3);

  Action a{};
  for (int j = 0; j < kArmJoints; ++j) {
    a[j] = q_left_[j];
    a[8 + j] = q_right_[j];
  }
  a[7] = static_cast<float>(gripper_left_);
  a[15] = static_cast<float>(gripper_right_);
  executed_ = a;
  const bool pressing = mode_ == ExpertMode::kDemonstration && seat_loss_press_m(t + dt) > 0.0;
  if (perturbation_m_ > 0.0 || drive_perturbation_m_ > 0.0 || pressing) {
    perturb(sim, t, dt, left_target, right_target);
  } else {
    // perturb()'s IK starts from these: keep them where the arms are, so that a press that
    // begins mid-episode starts from the drive pose.
    q_left_executed_ = q_left_;
    q_right_executed_ = q_right_;
  }
  return a;
}

void ScriptedExpert::perturb(const UnscrewSim& sim, double t_s, double dt_s, Pose left_target,
                             Pose right_target) {
  // While an arm travels to its target: the final descent (engage, descend) and everything
  // after it run clean, so every demonstration still seats and grasps, after re-centring from
  // wherever the perturbation left the arm. The drive has its own, smaller amplitude (the seat
  // holds within 1.5 mm of the axis), faded in over kDriveFadeIn_s so that the seat does not
  // start with a jump.
  constexpr double kDriveFadeIn_s = 0.3;
  const bool traveling = left_phase_ == "approach" || left_phase_ == "align";
  const bool driving = left_phase_ == "drive" && drive_perturbation_m_ > 0.0;
  const double left_amplitude_m =
      traveling ? perturbation_m_
      : driving
          ? drive_perturbation_m_ * std::min(1.0, (t_s - drive_phase_start_s_) / kDriveFadeIn_s)
          : 0.0;
  const double press_m = mode_ == ExpertMode::kDemonstration ? seat_loss_press_m(t_s + dt_s) : 0.0;
  left_target.pos[2] -= press_m;
  const bool left_on = left_amplitude_m > 0.0 || press_m > 0.0;
  const bool right_on = right_phase_ == "approach" && perturbation_m_ > 0.0;
  const double decay = std::exp(-dt_s / perturbation_tau_s_);
  const double kick = std::sqrt(1.0 - decay * decay);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 2; ++i) {
    left_unit_[i] = decay * left_unit_[i] + kick * normal(perturbation_rng_);
    right_unit_[i] = decay * right_unit_[i] + kick * normal(perturbation_rng_);
    left_applied_[i] = left_amplitude_m * left_unit_[i];
    left_target.pos[i] += left_applied_[i];
    if (right_on) right_target.pos[i] += perturbation_m_ * right_unit_[i];
  }
  q_left_executed_ = left_on ? sim.solve_ik(Arm::kLeft, left_target, q_left_executed_, 3) : q_left_;
  q_right_executed_ =
      right_on ? sim.solve_ik(Arm::kRight, right_target, q_right_executed_, 3) : q_right_;
  for (int j = 0; j < kArmJoints; ++j) {
    executed_[j] = q_left_executed_[j];
    executed_[8 + j] = q_right_executed_[j];
  }
}

}  // namespace craft::sim
