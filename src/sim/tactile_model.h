#pragma once
// The magnetometer tactile model: two pads (left and right finger of the left gripper), five
// magnetometers each, returning field magnitude in µT at a fixed sample rate. A sample is
//   baseline + SA(pad deformation from MuJoCo contact forces) + RA(driver vibration through the
//   grip) + drift + noise, quantised like an MLX90393.
// docs/simulator.md, "Tactile model", gives the equations and the source of each parameter.

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/driver_model.h"
#include "sim/sim_config.h"

namespace craft::sim {

inline constexpr int kPads = 2;
inline constexpr int kMagsPerPad = 5;

/// One MuJoCo contact on a pad face: where (pad coordinates of the magnetometer layout, mm) and
/// how hard (normal force, N).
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
struct TactileEpisodeParams {
  std::array<double, kPads * kMagsPerPad> baseline_ut{};
  std::array<double, kPads * kMagsPerPad> sa_gain{};           ///< relative sensitivity
  std::array<double, kPads * kMagsPerPad> tonal_coupling{};    ///< motor/gear path
  std::array<double, kPads * kMagsPerPad> impulse_coupling{};  ///< structure-borne path
  double grip_coupling = 1.0;       ///< lognormal, shared by all channels
  double mesh_ratio = 0.42;         ///< gear-mesh frequency / motor frequency
  std::array<double, 2> mode_hz{};  ///< driver structural resonances
  std::array<double, 2> mode_zeta{};
  std::array<double, 2> shear_dir{};  ///< direction of pad shear in the layout plane
};

class TactileModel {
 public:
  TactileModel(const TactileConfig& config, const std::array<std::array<float, 2>, 5>& layout_mm,
               uint64_t seed);

  /// Emits every sample whose time k / rate_hz lies in (t0_s, t1_s] (and t = 0 on the first
  /// call when t0_s < 0): appends 10 floats per sample (pad-major, [2, 5]) to `samples` and the
  /// time to `times`. `events` are the driver events of this interval.
  void advance(double t0_s, double t1_s, const TactileDrive& drive,
               const std::vector<DriverEvent>& events, std::vector<float>& samples,
               std::vector<double>& times);

  const TactileEpisodeParams& episode_params() const { return ep_; }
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

  TactileConfig config_;
  std::array<std::array<float, 2>, 5> layout_mm_;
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
  std::array<double, kPads * kMagsPerPad> drift_{};
  std::array<double, kPads * kMagsPerPad> lowpass_{};
  std::array<double, kPads * kMagsPerPad> sa_state_{};
};

}  // namespace craft::sim
