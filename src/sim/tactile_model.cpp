#include "sim/tactile_model.h"

#include <algorithm>
#include <cmath>

namespace craft::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kPadTau_s = 0.02;           // elastomer relaxation of the SA response
constexpr double kShearTorqueArm_m = 0.016;  // handle radius: reaction torque -> pad shear force

// Impulse gains per event type (µT per N·m released, before the vibration gain).
double impulse_gain(DriverEventType type) {
  switch (type) {
    case DriverEventType::kDetent:
      return 2.4;
    case DriverEventType::kBreakaway:
      return 6.0;
    case DriverEventType::kCamOut:
      return 5.0;
    case DriverEventType::kStickSlip:
      return 6.0;
    case DriverEventType::kRelease:
      return 2.0;
    case DriverEventType::kSkip:
      return 4.0;
  }
  return 0.0;
}
}  // namespace

TactileModel::TactileModel(const TactileConfig& config, uint64_t seed)
    : config_(config),
      geometry_(sim_tactile_geometry(config)),
      channels_(geometry_.sensors * geometry_.taxels),
      rng_(seed) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const auto between = [&](double lo, double hi) { return lo + (hi - lo) * uni(rng_); };
  const auto n = static_cast<size_t>(channels_);
  ep_.baseline_ut.resize(n);
  ep_.sa_gain.resize(n);
  ep_.tonal_coupling.resize(n);
  ep_.impulse_coupling.resize(n);
  for (size_t i = 0; i < n; ++i) {
    ep_.baseline_ut[i] = between(config.baseline_ut.lo, config.baseline_ut.hi);
    ep_.sa_gain[i] = between(0.8, 1.2);
    ep_.tonal_coupling[i] = between(0.5, 1.5);
    ep_.impulse_coupling[i] = between(0.5, 1.5);
  }
  ep_.grip_coupling = std::exp(config.coupling_sigma * normal_(rng_));
  ep_.mesh_ratio = 0.42 * between(0.95, 1.05);
  ep_.mode_hz = {between(80.0, 110.0), between(140.0, 185.0)};
  ep_.mode_zeta = {between(0.03, 0.06), between(0.04, 0.08)};
  const double angle = between(0.0, kTwoPi);
  ep_.shear_dir = {std::cos(angle), std::sin(angle)};
  const double dt = 1.0 / config.rate_hz;
  for (int m = 0; m < 2; ++m) {
    const double w = kTwoPi * std::min(ep_.mode_hz[m], 0.45 * config.rate_hz);
    const double r = std::exp(-ep_.mode_zeta[m] * w * dt);
    modes_[m].a1 = 2.0 * r * std::cos(w * dt);
    modes_[m].a2 = r * r;
    mode_norm_[m] = std::sin(w * dt);  // unit peak ringing whatever the sample rate
  }
  const size_t values = n * static_cast<size_t>(geometry_.axes);
  drift_.resize(values);
  for (size_t i = 0; i < values; ++i) drift_[i] = config.drift_ut * normal_(rng_);
  lowpass_.assign(values, 0.0);
  sa_state_.assign(values, 0.0);
  sa_target_.assign(values, 0.0);
  // Drawn last, so that the magnitude skins' draws are those of the paper's model.
  if (geometry_.axes == 3) draw_vector_params(uni);
}

void TactileModel::draw_vector_params(std::uniform_real_distribution<double>& uni) {
  const auto push_unit = [](std::vector<double>& out, double x, double y, double z) {
    const double norm = std::sqrt(x * x + y * y + z * z);
    out.insert(out.end(), {x / norm, y / norm, z / norm});
  };
  for (int64_t p = 0; p < geometry_.sensors; ++p) {
    // The handle twists about the spindle, which runs along the fingers (layout x): the pad
    // surface then moves across them (layout y), in opposite senses on the two pads.
    const double twist = kTwoPi / 4.0 + 0.6 * (uni(rng_) - 0.5);
    const double sense = p == 0 ? 1.0 : -1.0;
    for (int64_t i = 0; i < geometry_.taxels; ++i) {
      // Named draws: the order of a call's arguments is unspecified.
      std::array<double, 7> u{};
      for (double& value : u) value = uni(rng_);
      push_unit(ep_.rest_dir, 0.5 * (u[0] - 0.5), 0.5 * (u[1] - 0.5), 1.0);
      const double angle = twist + 0.4 * (u[2] - 0.5);
      push_unit(ep_.tonal_dir, sense * std::cos(angle), sense * std::sin(angle),
                0.4 * (u[3] - 0.5));
      push_unit(ep_.impulse_dir, 2.0 * u[4] - 1.0, 2.0 * u[5] - 1.0, 0.3 + 0.7 * u[6]);
    }
  }
}

void TactileModel::sa_targets(const TactileDrive& drive) {
  const double kernel_den = 2.0 * config_.sa_kernel_mm * config_.sa_kernel_mm;
  const DriverState& d = drive.driver;
  const double shear_n = 0.5 * drive.bit_axial_n + std::abs(d.torque_nm) / kShearTorqueArm_m * 0.05;
  const bool vectors = geometry_.axes == 3;
  for (int64_t p = 0; p < geometry_.sensors; ++p) {
    for (int64_t i = 0; i < geometry_.taxels; ++i) {
      const int64_t ch = p * geometry_.taxels + i;
      const double mx = geometry_.layout_mm[2 * ch];
      const double my = geometry_.layout_mm[2 * ch + 1];
      double pressure_n = 0.0;
      for (const PadContact& c : drive.pads[p]) {
        const double dx = c.x_mm - mx;
        const double dy = c.y_mm - my;
        pressure_n += c.normal_n * std::exp(-(dx * dx + dy * dy) / kernel_den);
      }
      const double sa =
          config_.sa_saturation_ut * std::tanh(config_.sa_gain_ut_per_n * ep_.sa_gain[ch] *
                                               pressure_n / config_.sa_saturation_ut);
      // Shear moves the magnet sideways: channels on one side rise, the other side falls, in
      // proportion to their offset in units of the paper's 5 mm pitch (its calibration).
      const double side = (ep_.shear_dir[0] * mx + ep_.shear_dir[1] * my) / 5.0;
      const double along_rest =
          sa + config_.shear_gain_ut_per_n * shear_n * (p == 0 ? side : -side);
      if (!vectors) {
        sa_target_[ch] = along_rest;
        continue;
      }
      // A field vector also sees the sideways displacement itself, in the pad's plane.
      const double sideways = config_.shear_gain_ut_per_n * shear_n * (p == 0 ? 1.0 : -1.0);
      const double* rest = &ep_.rest_dir[3 * ch];
      sa_target_[3 * ch] = along_rest * rest[0] + sideways * ep_.shear_dir[0];
      sa_target_[3 * ch + 1] = along_rest * rest[1] + sideways * ep_.shear_dir[1];
      sa_target_[3 * ch + 2] = along_rest * rest[2];
    }
  }
}

TactileModel::Vibration TactileModel::vibrate(const DriverState& d, double motor_hz,
                                              const StepConstants& k,
                                              const std::vector<DriverEvent>& events, double t,
                                              size_t& next_event) {
  const double dt = k.dt;
  // Motor and gear-mesh tones; the mesh grows with load and is modulated once per screw turn.
  motor_phase_ += kTwoPi * motor_hz * dt;
  mesh_phase_ += kTwoPi * motor_hz * ep_.mesh_ratio * dt;
  second_phase_ += kTwoPi * 2.0 * motor_hz * dt;
  double tonal = 0.0;
  if (d.motor_on) {
    const double load = d.load_fraction;
    const double motor_amp = 0.45 * (1.0 + 0.5 * load);
    const double mesh_amp = 0.15 + 2.2 * load;
    tonal = motor_amp * (std::sin(motor_phase_) + 0.3 * std::sin(second_phase_ + 1.1)) +
            mesh_amp * std::sin(mesh_phase_) * (1.0 + 0.25 * std::sin(d.screw_angle_rad));
  }
  // Thread rumble: band-limited noise whose level follows the running torque.
  band_state_[0] += k.rumble_lp * (normal_(rng_) - band_state_[0]);
  const double before_hp = band_state_[1];
  band_state_[1] += k.rumble_hp * (band_state_[0] - band_state_[1]);
  const bool driving = d.clutch == ClutchState::kDriving;
  const double rumble = driving ? 14.0 * d.torque_nm * (band_state_[0] - before_hp) : 0.0;
  // Impulses (detents, breakaway, cam-out, stick-slip, release, skips) ring the driver's modes.
  double kick = 0.0;
  while (next_event < events.size() && events[next_event].t_s <= t + 1e-12) {
    kick += impulse_gain(events[next_event].type) * events[next_event].magnitude_nm;
    ++next_event;
  }
  const double ring0 = modes_[0].step(kick * mode_norm_[0]);
  const double ring1 = modes_[1].step(kick * mode_norm_[1]);
  return {tonal + rumble, ring0 + 0.6 * ring1};
}

void TactileModel::emit_magnitudes(const Vibration& v, const StepConstants& k,
                                   std::vector<float>& samples) {
  const double vib = config_.vibration_gain_ut * ep_.grip_coupling;
  for (int64_t ch = 0; ch < channels_; ++ch) {
    sa_state_[ch] += k.pad_alpha * (sa_target_[ch] - sa_state_[ch]);
    const double ra =
        vib * (ep_.tonal_coupling[ch] * v.tonal + ep_.impulse_coupling[ch] * v.structural);
    lowpass_[ch] += k.lp_alpha * (ra - lowpass_[ch]);
    drift_[ch] = k.drift_decay * drift_[ch] + k.drift_kick * normal_(rng_);
    double b = ep_.baseline_ut[ch] + sa_state_[ch] + lowpass_[ch] + drift_[ch] +
               config_.noise_ut * normal_(rng_);
    if (config_.lsb_ut > 0.0) b = std::round(b / config_.lsb_ut) * config_.lsb_ut;
    samples.push_back(static_cast<float>(std::max(0.0, b)));
  }
}

void TactileModel::emit_vectors(const Vibration& v, const StepConstants& k,
                                std::vector<float>& samples) {
  const double vib = config_.vibration_gain_ut * ep_.grip_coupling;
  for (int64_t ch = 0; ch < channels_; ++ch) {
    const double tonal = vib * ep_.tonal_coupling[ch] * v.tonal;
    const double structural = vib * ep_.impulse_coupling[ch] * v.structural;
    for (int64_t a = 0; a < 3; ++a) {
      const int64_t i = 3 * ch + a;
      sa_state_[i] += k.pad_alpha * (sa_target_[i] - sa_state_[i]);
      const double ra = tonal * ep_.tonal_dir[i] + structural * ep_.impulse_dir[i];
      lowpass_[i] += k.lp_alpha * (ra - lowpass_[i]);
      drift_[i] = k.drift_decay * drift_[i] + k.drift_kick * normal_(rng_);
      double b = ep_.baseline_ut[ch] * ep_.rest_dir[i] + sa_state_[i] + lowpass_[i] + drift_[i] +
                 config_.noise_ut * normal_(rng_);
      if (config_.lsb_ut > 0.0) b = std::round(b / config_.lsb_ut) * config_.lsb_ut;
      samples.push_back(static_cast<float>(b));
    }
  }
}

void TactileModel::advance(double t0_s, double t1_s, const TactileDrive& drive,
                           const std::vector<DriverEvent>& events, std::vector<float>& samples,
                           std::vector<double>& times) {
  const double dt = 1.0 / config_.rate_hz;
  const DriverState& d = drive.driver;
  StepConstants k{};
  k.dt = dt;
  // Thread rumble band: one-pole high-pass at 20 Hz after a one-pole low-pass at 60 Hz.
  k.rumble_lp = 1.0 - std::exp(-kTwoPi * 60.0 * dt);
  k.rumble_hp = 1.0 - std::exp(-kTwoPi * 20.0 * dt);
  k.lp_alpha = 1.0 - std::exp(-kTwoPi * config_.bandwidth_hz * dt);
  k.pad_alpha = 1.0 - std::exp(-dt / kPadTau_s);
  k.drift_decay = std::exp(-dt / config_.drift_tau_s);
  k.drift_kick = config_.drift_ut * std::sqrt(1.0 - k.drift_decay * k.drift_decay);
  sa_targets(drive);

  const double motor_hz = d.motor_on ? drive.gear_ratio * d.spindle_rad_s / kTwoPi : 0.0;
  size_t next_event = 0;
  for (;;) {
    const double t = static_cast<double>(next_sample_) * dt;
    if (t > t1_s + 1e-12) break;
    const bool first = next_sample_ == 0 && t0_s < 0.0;
    if (t <= t0_s + 1e-12 && !first) {
      ++next_sample_;
      continue;
    }
    const Vibration v = vibrate(d, motor_hz, k, events, t, next_event);
    if (geometry_.axes == 1) {
      emit_magnitudes(v, k, samples);
    } else {
      emit_vectors(v, k, samples);
    }
    times.push_back(t);
    ++next_sample_;
  }
}

}  // namespace craft::sim
