#pragma once
// Settings of the MuJoCo unscrew simulator (configs/sim_unscrew.json is the default mapping).
// docs/simulator.md explains every field and where its value comes from.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"

namespace craft::sim {

// The field-table to_json (core/config.h), found by argument-dependent lookup for this
// namespace's structs.
using craft::to_json;

enum class TorqueCondition : uint8_t { kSufficient, kInsufficient };

/// A closed interval [lo, hi] sampled uniformly per episode.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};
/// A Range as a field: [lo, hi] with lo <= hi.
void read_value(JsonFields& fields, const char* key, Range& out);
Json write_value(const Range& range);

/// How a simulated pad's taxels are laid out (docs/simulator.md, "Other skins").
enum class TaxelPattern : uint8_t { kPlus, kGrid };
constexpr std::array<EnumName<TaxelPattern>, 2> enum_names(TaxelPattern) {
  return {{{TaxelPattern::kPlus, "plus"}, {TaxelPattern::kGrid, "grid"}}};
}

/// The magnetometer model (docs/simulator.md, "Tactile model"). The default skin is the
/// paper's: 2 pads x 5 magnetometers in a plus, field magnitudes, at 1 kHz.
struct TactileConfig {
  double rate_hz = 1000.0;  ///< sample rate, 100..20000 Hz
  /// Pads read: 1 (the left finger's) or 2 (both fingers of the left gripper).
  int64_t sensors = 2;
  /// Taxels per pad: plus 1 + 4k (a centre and k along each of -x, +x, -y, +y), grid k x k.
  int64_t taxels = 5;
  TaxelPattern pattern = TaxelPattern::kPlus;
  double pitch_mm = 5.0;  ///< spacing of neighbouring taxels
  /// 1: each taxel's field magnitude (the paper's); 3: its field vector (x, y in the pad's
  /// plane, z normal to it), where shear and torsional vibration show.
  int64_t axes = 1;
  Range baseline_ut = {30.0, 80.0};  ///< per-magnetometer offset range, µT
  double sa_gain_ut_per_n = 6.0;     ///< pad normal force to field change at the kernel peak
  double sa_kernel_mm = 3.5;         ///< Gaussian spread of a contact over the pad
  double sa_saturation_ut = 400.0;   ///< soft saturation of the SA response
  double shear_gain_ut_per_n = 1.5;  ///< bit axial load and reaction torque to pad shear
  double vibration_gain_ut = 6.0;    ///< RA level at unit grip coupling
  double coupling_sigma = 0.35;      ///< lognormal spread of the per-episode grip coupling
  double noise_ut = 0.6;             ///< white noise, µT RMS (MLX90393 at a mid filter)
  double drift_ut = 0.8;             ///< stationary std of the thermal drift, µT
  double drift_tau_s = 4.0;          ///< drift correlation time
  double lsb_ut = 0.15;              ///< quantisation step (MLX90393 gain 5, res 0)
  double bandwidth_hz = 250.0;       ///< pad + sensor low-pass corner
  template <class V>
  void fields(V& v) {
    v("rate_hz", rate_hz);
    v("sensors", sensors);
    v("taxels", taxels);
    v("pattern", pattern);
    v("pitch_mm", pitch_mm);
    v("axes", axes);
    v("baseline_ut", baseline_ut);
    v("sa_gain_ut_per_n", sa_gain_ut_per_n);
    v("sa_kernel_mm", sa_kernel_mm);
    v("sa_saturation_ut", sa_saturation_ut);
    v("shear_gain_ut_per_n", shear_gain_ut_per_n);
    v("vibration_gain_ut", vibration_gain_ut);
    v("coupling_sigma", coupling_sigma);
    v("noise_ut", noise_ut);
    v("drift_ut", drift_ut);
    v("drift_tau_s", drift_tau_s);
    v("lsb_ut", lsb_ut);
    v("bandwidth_hz", bandwidth_hz);
  }
};

/// The skin a TactileConfig simulates: its counts, "sensor_<i>" names and the pattern's taxel
/// positions (the plus of 5 at 5 mm is the paper's default layout).
TactileGeometry sim_tactile_geometry(const TactileConfig& config);

/// How the scripted expert records demonstrations (craft generate).
struct DemonstrationConfig {
  /// DART-style noise (Laskey et al. 2017): while an arm approaches its target, the executed
  /// Cartesian target wanders by an Ornstein-Uhlenbeck offset of this standard deviation per
  /// horizontal axis, and the recorded action is the expert's command from the perturbed state.
  /// The demonstrations then show how to re-centre on the screw, which a policy that imitates
  /// only clean demonstrations never sees. 0 = clean demonstrations.
  double perturbation_mm = 0.0;
  double perturbation_tau_s = 0.3;  ///< correlation time of the offset
  /// The same noise during the drive (the bit seated, the screw turning), at its own amplitude:
  /// the demonstrations then show how the bit is kept on the screw axis, which the expert does
  /// from the true head position. 0 = a clean drive.
  double drive_perturbation_mm = 0.0;
  /// Insufficient-torque demonstrations go on after the safe pose: the operator resets the
  /// torque reset_delay_s later and the expert tries again, as after a recovery. Policies
  /// resumed after a recovery learn the retry from these.
  bool retry = false;
  double reset_delay_s = 1.0;
  double retry_episode_s = 25.0;  ///< length of the demonstrations that retry
  /// How long the expert keeps the bit on the screw once it is out, before the lift. Longer
  /// dwells leave a policy that runs its chunks open loop a margin to lift late rather than
  /// early. (The closed-loop scripted policy always dwells 0.1 s: the estimators are trained
  /// on demonstrations with the default.)
  double release_dwell_s = 0.1;
  /// How long the right arm holds still around the loose screw's head before its fingers close
  /// (0 = they close as soon as the descent ends). A policy that closes a little early then
  /// still closes around the head rather than above it. (The closed-loop scripted policy never
  /// holds.)
  double grasp_settle_s = 0.0;
  /// How far off the head's axis the right arm closes, along its fingers' closing axis (the
  /// world x; 0 = on the axis, as the expert aims). Shows how a grasp that a policy places off
  /// the axis fares in the carry: the near finger pushes the loose screw across before the far
  /// one meets it, and the screw leaves the fixture tilted.
  double grasp_offset_mm = 0.0;
  template <class V>
  void fields(V& v) {
    v("perturbation_mm", perturbation_mm);
    v("perturbation_tau_s", perturbation_tau_s);
    v("drive_perturbation_mm", drive_perturbation_mm);
    v("retry", retry);
    v("reset_delay_s", reset_delay_s);
    v("retry_episode_s", retry_episode_s);
    v("release_dwell_s", release_dwell_s);
    v("grasp_settle_s", grasp_settle_s);
    v("grasp_offset_mm", grasp_offset_mm);
  }
};

/// The scripted expert's seat losses: once per episode, with `probability`, it presses the bit
/// press_mm deeper than its drive depth for a span drawn from span_s, starting 0.2-0.6 s into the
/// drive; the tip leaves the seat below the recess and skates (docs/simulator.md, "Labels"),
/// then the expert eases back and it re-seats. In demonstrations only the executed action
/// carries the press (the record keeps the clean command, as with the perturbations), so a
/// policy learns the re-seat; the closed-loop scripted policy commands it itself. Its own
/// generator: the episode's other draws do not move.
struct SeatLossConfig {
  double probability = 0.0;
  Range span_s = {0.6, 1.6};
  double press_mm = 6.0;
  template <class V>
  void fields(V& v) {
    v("probability", probability);
    v("span_s", span_s);
    v("press_mm", press_mm);
  }
};

struct SimConfig {
  std::string scene;                  ///< MJCF path; empty = assets/unscrew.xml of the source tree
  double physics_timestep_s = 0.001;  ///< <= 0.001 (1 kHz or finer)
  double control_rate_hz = 50.0;      ///< action, image and label rate
  double episode_s = 15.0;            ///< demonstration length
  int image_height = 120;
  int image_width = 160;
  std::vector<std::string> cameras = {"global", "left_wrist", "right_wrist"};
  bool render = true;  ///< false: no images (fast generation)
  /// Render every k-th control step only; images keep the last frame in between (rollout
  /// timelines need a few frames, not 50 per second).
  int64_t render_every_steps = 1;

  // Screwdriver and screw (torques at the spindle, N·m).
  Range breakaway_nm = {0.45, 0.75};
  Range sufficient_ratio = {1.25, 1.9};    ///< clutch setting / breakaway, sufficient torque
  Range insufficient_ratio = {0.45, 0.8};  ///< clutch setting / breakaway, insufficient torque
  Range running_ratio = {0.25, 0.4};       ///< thread running torque / breakaway
  Range motor_speed_rpm = {300.0, 450.0};  ///< no-load spindle speed
  double stall_torque_nm = 2.5;            ///< motor + gearbox stall torque at the spindle
  double thread_pitch_mm = 1.0;            ///< M6 coarse
  double thread_length_mm = 8.0;           ///< engaged thread; the screw is out after this rise
  Range friction_scale = {0.8, 1.2};       ///< scales contact friction of pads, screw and bit
  Range slip_span_s = {1.8, 3.0};          ///< insufficient demos: how long the clutch slips
  double screw_jitter_mm = 2.0;            ///< fixture position jitter (uniform, each axis)
  double screw_yaw_jitter_deg = 30.0;
  /// The head's recess (assets/unscrew.xml, "screw_recess_*"): walls that hold the seated bit
  /// within 1.0 mm of the axis and guide a tip that lands inside their 3.9 mm mouth into the
  /// seat, as a hex or cross recess does. On by default, the plant of the published results;
  /// false gives the flat head, where only the arm keeps the bit on the axis (the plant of the
  /// runs before the tenth in docs/lab-notebook.md).
  bool screw_recess = true;
  /// The right pads' contact impedance (solimp 0.99 0.99 0.001 with solmix 100, so that it
  /// overrides the screw's MuJoCo default of 0.9 0.95 0.001). MuJoCo's soft friction lets a
  /// squeezed body creep under a steady load, and the lighter the body the faster: the 10 g
  /// screw sank 5 mm through the expert's 6.6 N squeeze during the carry, and a close 4 mm off
  /// the axis let it slip out below the pads (docs/simulator.md). On by default, the plant of
  /// the published results; false gives MuJoCo's soft grip (the runs before the thirteenth in
  /// docs/lab-notebook.md).
  bool firm_grip = true;
  double lighting_jitter = 0.15;  ///< relative jitter of light intensity
  double texture_jitter = 0.08;   ///< relative jitter of table / fixture colours

  TactileConfig tactile;
  DemonstrationConfig demonstrations;
  SeatLossConfig seat_loss;

  template <class V>
  void fields(V& v) {
    v("scene", scene);
    v("physics_timestep_s", physics_timestep_s);
    v("control_rate_hz", control_rate_hz);
    v("episode_s", episode_s);
    v("image_height", image_height);
    v("image_width", image_width);
    v("cameras", cameras);
    v("render", render);
    v("render_every_steps", render_every_steps);
    v("breakaway_nm", breakaway_nm);
    v("sufficient_ratio", sufficient_ratio);
    v("insufficient_ratio", insufficient_ratio);
    v("running_ratio", running_ratio);
    v("motor_speed_rpm", motor_speed_rpm);
    v("stall_torque_nm", stall_torque_nm);
    v("thread_pitch_mm", thread_pitch_mm);
    v("thread_length_mm", thread_length_mm);
    v("friction_scale", friction_scale);
    v("slip_span_s", slip_span_s);
    v("screw_jitter_mm", screw_jitter_mm);
    v("screw_yaw_jitter_deg", screw_yaw_jitter_deg);
    v("screw_recess", screw_recess);
    v("firm_grip", firm_grip);
    v("lighting_jitter", lighting_jitter);
    v("texture_jitter", texture_jitter);
    v("tactile", tactile);
    v("demonstrations", demonstrations);
    v("seat_loss", seat_loss);
  }
  /// Error "<source>: sim.<field>: expected ..., found ..." for the first bad field.
  void validate(const std::string& source = "") const;
  /// Physics steps per control step (an integer; validate() checks it).
  int substeps() const;
  /// Control steps of a demonstration under `condition` (retrying ones run longer).
  int64_t episode_steps(TorqueCondition condition = TorqueCondition::kSufficient) const;
  /// The scene file actually loaded.
  std::string scene_path() const;
};

/// Reads a SimConfig JSON file (the whole file is the mapping); empty path = defaults.
SimConfig load_sim_config(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace craft::sim
