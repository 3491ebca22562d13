#pragma once
// The magnetometer tactile model: up to two pads (left and right finger of the left gripper),
// each with the taxels of sim.tactile's pattern, returning field magnitudes (the paper's skin: 2
// pads x 5 in a plus) or field vectors in µT at a fixed sample rate. A sample is
//   baseline + SA(pad deformation from MuJoCo contact forces) + RA(driver vibration through the
//   grip) + drift + noise, quantised like an MLX90393.
// docs/simulator.md, "Tactile model" and "Other skins", gives the equations and the source of
// each parameter.

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/driver_model.h"
#include "sim/sim_config.h"

namespace craft::sim {

inline constexpr int kPads = 2;  ///< finger pads of the left gripper that contacts can touch

/// One MuJoCo contact on a pad face: where (pad coordinates of the taxel layout, mm) and how
/// hard (normal force, N).
struct PadContact {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double normal_n = 0.0;
};

/// What drives the sensors during one physics step.
struct TactileDrive {
  std::array<std::vector<PadContact>, kPads> pads;
  double bit_axial_n = 0.0;  ///< bit-head normal force: shears the pads through the jig
  DriverState driver;
  double gear_ratio = 22.0;
};

/// Per-episode draws of the sensor and the grip (public so that tests and docs can read them).
/// Per-taxel vectors are [S * M], pad-major.
struct TactileEpisodeParams {
  std::vector<double> baseline_ut;       ///< rest field magnitude
  std::vector<double> sa_gain;           ///< relative sensitivity
  std::vector<double> tonal_coupling;    ///< motor/gear path
  std::vector<double> impulse_coupling;  ///< structure-borne path
  double grip_coupling = 1.0;            ///< lognormal, shared by all channels
  double mesh_ratio = 0.42;              ///< gear-mesh frequency / motor frequency
  std::array<double, 2> mode_hz{};       ///< driver structural resonances
  std::array<double, 2> mode_zeta{};
  std::array<double, 2> shear_dir{};  ///< direction of pad shear in the layout plane
  // Field-vector skins only, [S * M, 3] unit vectors (x, y in the pad's plane, z normal):
  std::vector<double> rest_dir;     ///< the magnet's rest field at the chip: mostly normal
  std::vector<double> tonal_dir;    ///< the drive's torque ripple twists the handle: in-plane
  std::vector<double> impulse_dir;  ///< the driver's ringing bending modes: any direction
};

class TactileModel {
 public:
  TactileModel(const TactileConfig& config, uint64_t seed);

  /// Emits every sample whose time k / rate_hz lies in (t0_s, t1_s] (and t = 0 on the first
  /// call when t0_s < 0): appends geometry().values_per_sample() floats per sample ([S, M] or
  /// [S, M, 3]) to `samples` and the time to `times`. `events` are the driver events of this
  /// interval.
  void advance(double t0_s, double t1_s, const TactileDrive& drive,
               const std::vector<DriverEvent>& events, std::vector<float>& samples,
               std::vector<double>& times);

  const TactileEpisodeParams& episode_params() const { return ep_; }
  const TactileGeometry& geometry() const { return geometry_; }
  double rate_hz() const { return config_.rate_hz; }

 private:
  struct Resonator {
    double a1 = 0, a2 = 0, y1 = 0, y2 = 0;
    double step(double x) {
      const double y = x + a1 * y1 - a2 * y2;
      y2 = y1;
      y1 = y;
      return y;
    }
  };
  /// The vibration paths at one sample, before each taxel's coupling.
  struct Vibration {
    double tonal = 0.0;       ///< motor and mesh tones plus thread rumble
    double structural = 0.0;  ///< ringing of the driver's modes
  };
  /// What one advance() call's samples share: its rates and filter coefficients.
  struct StepConstants {
    double dt, rumble_lp, rumble_hp, lp_alpha, pad_alpha, drift_decay, drift_kick;
  };

  void draw_vector_params(std::uniform_real_distribution<double>& uni);
  /// SA targets per value ([S * M] or [S * M * 3]): contact force and shear are constant over
  /// the physics step.
  void sa_targets(const TactileDrive& drive);
  Vibration vibrate(const DriverState& d, double motor_hz, const StepConstants& k,
                    const std::vector<DriverEvent>& events, double t, size_t& next_event);
  void emit_magnitudes(const Vibration& v, const StepConstants& k, std::vector<float>& samples);
  void emit_vectors(const Vibration& v, const StepConstants& k, std::vector<float>& samples);

  TactileConfig config_;
  TactileGeometry geometry_;
  int64_t channels_ = 0;  ///< S * M
  TactileEpisodeParams ep_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int64_t next_sample_ = 0;
  double motor_phase_ = 0.0;
  double mesh_phase_ = 0.0;
  double second_phase_ = 0.0;
  std::array<Resonator, 2> modes_;
  std::array<double, 2> mode_norm_{};
  std::array<double, 2> band_state_{};  ///< 20-60 Hz thread rumble (two one-pole stages)
  // Per value ([S * M] or [S * M * 3]):
  std::vector<double> drift_;
  std::vector<double> lowpass_;
  std::vector<double> sa_state_;
  std::vector<double> sa_target_;
};

}  // namespace craft::sim
