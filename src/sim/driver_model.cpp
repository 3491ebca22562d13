#include "sim/driver_model.h"

#include <algorithm>
#include <cmath>

#include "core/config.h"

namespace craft::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kMotorTau_s = 0.03;     // speed lag of a small DC motor with gearbox
constexpr double kFreeTorque_nm = 0.02;  // gearbox drag with no load

// The most torque the spindle passes on: the clutch's setting or the motor's stall torque.
double torque_cap_nm(const DriverParams& p) {
  return std::min(p.clutch_nm, p.stall_nm);
}

// The motor's speed-torque line.
double speed_at(const DriverParams& p, double torque_nm) {
  return p.no_load_rad_s * (1.0 - torque_nm / p.stall_nm);
}
}  // namespace

constexpr std::array<EnumName<ClutchState>, 7> enum_names(ClutchState) {
  return {{{ClutchState::kOff, "off"},
           {ClutchState::kFree, "free"},
           {ClutchState::kWindup, "windup"},
           {ClutchState::kDriving, "driving"},
           {ClutchState::kSlipping, "slipping"},
           {ClutchState::kCamOut, "cam-out"},
           {ClutchState::kSkating, "skating"}}};
}

const char* clutch_state_name(ClutchState state) {
  return enum_name(state);
}

DriverModel::DriverModel(const DriverParams& params, uint64_t seed) : params_(params), rng_(seed) {}

std::vector<DriverEvent> DriverModel::take_events() {
  std::vector<DriverEvent> out;
  out.swap(events_);
  return out;
}

void DriverModel::approach_speed(double target_rad_s, double dt_s, double tau_s) {
  state_.spindle_rad_s += (target_rad_s - state_.spindle_rad_s) * std::min(1.0, dt_s / tau_s);
}

void DriverModel::step(double t_s, double dt_s, bool seated, double axial_force_n) {
  const DriverParams& p = params_;
  DriverState& s = state_;

  // Push-to-start switch with hysteresis.
  if (!s.motor_on && axial_force_n >= p.start_force_n) s.motor_on = true;
  if (s.motor_on && axial_force_n < p.stop_force_n) s.motor_on = false;

  if (!s.motor_on) {
    s.clutch = ClutchState::kOff;
    s.torque_nm = 0.0;
    windup_elapsed_s_ = 0.0;
    approach_speed(0.0, dt_s, 0.02);
  } else if (!seated && !s.released) {
    step_skating(t_s, dt_s, axial_force_n);
  } else if (s.released) {
    s.clutch = ClutchState::kFree;
    s.torque_nm = kFreeTorque_nm;
    windup_elapsed_s_ = 0.0;
    approach_speed(speed_at(p, kFreeTorque_nm), dt_s, kMotorTau_s);
  } else if (cam_out_left_s_ > 0.0) {
    // The bit rides up the recess flanks: load drops, the motor spins up, then it re-seats.
    s.clutch = ClutchState::kCamOut;
    s.torque_nm = kFreeTorque_nm;
    cam_out_left_s_ -= dt_s;
    approach_speed(speed_at(p, kFreeTorque_nm), dt_s, kMotorTau_s);
    if (cam_out_left_s_ <= 0.0) windup_elapsed_s_ = 0.0;
  } else if (!s.loose) {
    step_seized(t_s, dt_s);
  } else {
    step_turning(t_s, dt_s);
  }

  if (s.clutch != ClutchState::kSkating) {
    s.skating_s = 0.0;
    skate_rad_ = 0.0;
  }
  maybe_cam_out(t_s, dt_s, axial_force_n);
  s.load_fraction = s.torque_nm / p.stall_nm;
  engaged_ = seated && s.motor_on;
}

void DriverModel::step_seized(double t_s, double dt_s) {
  const DriverParams& p = params_;
  DriverState& s = state_;
  const double torque_cap = torque_cap_nm(p);
  windup_elapsed_s_ += dt_s;
  const double ramp = std::min(1.0, windup_elapsed_s_ / p.windup_s);
  const double applied = torque_cap * ramp;
  if (applied >= p.breakaway_nm) {
    s.loose = true;
    s.clutch = ClutchState::kDriving;
    s.torque_nm = p.breakaway_nm;
    events_.push_back({t_s + dt_s, DriverEventType::kBreakaway, p.breakaway_nm});
  } else if (ramp < 1.0) {
    s.clutch = ClutchState::kWindup;
    s.torque_nm = applied;
    approach_speed(0.0, dt_s, 0.005);  // the seized screw stops the spindle
  } else {
    // Ratchet: the clutch input turns against the detent springs; each detent that snaps over
    // releases the stored torque and loads it again (a sawtooth).
    s.clutch = ClutchState::kSlipping;
    const double mean_torque = 0.6 * torque_cap;
    approach_speed(speed_at(p, mean_torque), dt_s, kMotorTau_s);
    const double detent = kTwoPi / p.clutch_detents;
    const double before = s.clutch_slip_rad;
    s.clutch_slip_rad += s.spindle_rad_s * dt_s;
    const double phase = std::fmod(s.clutch_slip_rad, detent) / detent;
    s.torque_nm = torque_cap * (0.3 + 0.7 * phase);
    add_crossings(before, s.clutch_slip_rad, detent, t_s, dt_s, DriverEventType::kDetent,
                  torque_cap);
  }
}

void DriverModel::step_turning(double t_s, double dt_s) {
  const DriverParams& p = params_;
  DriverState& s = state_;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  s.clutch = ClutchState::kDriving;
  const double progress = s.screw_rise_m / p.thread_length_m;
  // Once-per-turn friction ripple (thread runout) and stick-slip dips.
  stick_slip_dip_ *= std::exp(-dt_s / 0.01);
  if (uni(rng_) < p.stick_slip_rate_hz * dt_s) {
    const double dip = 0.3 + 0.4 * uni(rng_);
    stick_slip_dip_ += dip;
    events_.push_back({t_s + dt_s * uni(rng_), DriverEventType::kStickSlip, dip * p.running_nm});
  }
  const double load = p.running_nm * (1.0 - 0.4 * progress) *
                      (1.0 + 0.12 * std::sin(s.screw_angle_rad)) *
                      std::max(0.2, 1.0 - stick_slip_dip_);
  s.torque_nm = std::min(load, torque_cap_nm(p));
  approach_speed(speed_at(p, s.torque_nm), dt_s, kMotorTau_s);
  s.screw_angle_rad += s.spindle_rad_s * dt_s;
  s.screw_rise_m = p.pitch_m * s.screw_angle_rad / kTwoPi;
  if (s.screw_rise_m >= p.thread_length_m) {
    s.screw_rise_m = p.thread_length_m;
    s.released = true;
    events_.push_back({t_s + dt_s, DriverEventType::kRelease, s.torque_nm});
  }
}

void DriverModel::step_skating(double t_s, double dt_s, double axial_force_n) {
  const DriverParams& p = params_;
  DriverState& s = state_;
  s.clutch = ClutchState::kSkating;
  s.torque_nm = kFreeTorque_nm;
  windup_elapsed_s_ = 0.0;
  s.skating_s += dt_s;
  approach_speed(speed_at(p, kFreeTorque_nm), dt_s, kMotorTau_s);
  // One skip per recess lobe the spinning tip passes, harder the harder the bit is pushed (up to
  // what the clutch passes); no random draw, so a skate leaves the driver's other draws alone.
  const double before = skate_rad_;
  skate_rad_ += s.spindle_rad_s * dt_s;
  add_crossings(before, skate_rad_, kTwoPi / p.recess_lobes, t_s, dt_s, DriverEventType::kSkip,
                std::min(p.skip_nm_per_n * axial_force_n, torque_cap_nm(p)));
}

void DriverModel::add_crossings(double before_rad, double after_rad, double period_rad, double t_s,
                                double dt_s, DriverEventType type, double magnitude_nm) {
  const double first = std::floor(before_rad / period_rad);
  const auto crossings = static_cast<int64_t>(std::floor(after_rad / period_rad) - first);
  for (int64_t k = 1; k <= crossings; ++k) {
    const double angle = (first + static_cast<double>(k)) * period_rad;
    const double frac = (angle - before_rad) / std::max(1e-12, after_rad - before_rad);
    events_.push_back({t_s + frac * dt_s, type, magnitude_nm});
  }
}

void DriverModel::maybe_cam_out(double t_s, double dt_s, double axial_force_n) {
  const DriverParams& p = params_;
  const DriverState& s = state_;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  // Cam-out: the recess flanks push the bit out when the axial force is too low for the torque.
  const bool loaded = s.clutch == ClutchState::kWindup || s.clutch == ClutchState::kDriving ||
                      s.clutch == ClutchState::kSlipping;
  if (loaded) {
    const double needed_n = p.cam_out_force_per_nm * s.torque_nm;
    const double rate = p.cam_out_rate_hz / (1.0 + std::exp((axial_force_n - needed_n) / 1.5));
    if (uni(rng_) < rate * dt_s) {
      cam_out_left_s_ = 0.01 + 0.02 * uni(rng_);
      events_.push_back({t_s + dt_s * uni(rng_), DriverEventType::kCamOut, s.torque_nm});
    }
  }
}

}  // namespace craft::sim
