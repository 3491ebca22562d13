#include "sim/sim_config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"

namespace craft::sim {

void read_value(JsonFields& f, const char* key, Range& out) {
  if (!f.has(key)) return;
  std::vector<double> v;
  f.get(key, v);
  if (v.size() != 2 || !(v[0] <= v[1])) {
    std::ostringstream found;
    found << "[";
    for (size_t i = 0; i < v.size(); ++i) found << (i ? ", " : "") << v[i];
    found << "]";
    config_value_error(f.source(), f.path_of(key), "[lo, hi] with lo <= hi", found.str());
  }
  out = {v[0], v[1]};
}

Json write_value(const Range& r) {
  return Json::array({r.lo, r.hi});
}

namespace {

void demand_positive(const std::string& source, const std::string& path, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    config_value_error(source, path, "a finite value > 0", std::to_string(value));
  }
}

void demand_within(const std::string& source, const std::string& path, double value, double lo,
                   double hi, const std::string& expected) {
  if (value < lo || value > hi) config_value_error(source, path, expected, std::to_string(value));
}

void demand_range(const std::string& source, const std::string& path, const Range& r,
                  double min_lo) {
  if (!(r.lo >= min_lo) || !(r.hi >= r.lo) || !std::isfinite(r.hi)) {
    config_value_error(source, path, "[lo, hi] with " + std::to_string(min_lo) + " <= lo <= hi",
                       "[" + std::to_string(r.lo) + ", " + std::to_string(r.hi) + "]");
  }
}

// Half the pad face the taxels sit on (assets/unscrew.xml, class "pad"): layout x runs along
// the finger, y across it.
constexpr double kPadHalfLength_mm = 10.0;
constexpr double kPadHalfWidth_mm = 11.0;

constexpr int64_t kMaxTaxels = 1024;  // far above any skin's, far below a memory problem

/// Taxels per arm of a plus, or per side of a grid; -1 when `taxels` fits neither.
int64_t pattern_size(TaxelPattern pattern, int64_t taxels) {
  if (taxels < 1 || taxels > kMaxTaxels) return -1;
  if (pattern == TaxelPattern::kPlus) return (taxels - 1) % 4 == 0 ? (taxels - 1) / 4 : -1;
  const auto side = static_cast<int64_t>(std::lround(std::sqrt(static_cast<double>(taxels))));
  return side * side == taxels ? side : -1;
}

void validate_seat_loss(const std::string& source, const SeatLossConfig& l) {
  demand_within(source, "sim.seat_loss.probability", l.probability, 0.0, 1.0, "0..1");
  demand_range(source, "sim.seat_loss.span_s", l.span_s, 0.05);
  demand_within(source, "sim.seat_loss.press_mm", l.press_mm, 0.0, 20.0, "0..20 mm");
}

void validate_skin(const std::string& source, const TactileConfig& t) {
  if (!(t.rate_hz >= 100.0 && t.rate_hz <= 20000.0)) {
    config_value_error(source, "sim.tactile.rate_hz", "100..20000 Hz",
                       number_text(t.rate_hz) + " Hz");
  }
  if (t.sensors != 1 && t.sensors != 2) {
    config_value_error(source, "sim.tactile.sensors", "1 or 2 (the left gripper's finger pads)",
                       std::to_string(t.sensors));
  }
  if (t.axes != 1 && t.axes != 3) {
    config_value_error(source, "sim.tactile.axes", "1 (field magnitude) or 3 (field vector)",
                       std::to_string(t.axes));
  }
  const int64_t k = pattern_size(t.pattern, t.taxels);
  if (k < 0) {
    config_value_error(source, "sim.tactile.taxels",
                       t.pattern == TaxelPattern::kPlus
                           ? "1 + 4k taxels for the plus pattern (1, 5, 9, ..., at most 1024)"
                           : "k x k taxels for the grid pattern (1, 4, 9, 16, ..., at most 1024)",
                       std::to_string(t.taxels));
  }
  demand_positive(source, "sim.tactile.pitch_mm", t.pitch_mm);
  // The outermost taxel: k pitches out along x and y for a plus, (k - 1) / 2 for a grid.
  const double reach_mm = (t.pattern == TaxelPattern::kPlus ? static_cast<double>(k)
                                                            : 0.5 * static_cast<double>(k - 1)) *
                          t.pitch_mm;
  if (reach_mm > std::min(kPadHalfLength_mm, kPadHalfWidth_mm)) {
    config_value_error(source, "sim.tactile.pitch_mm",
                       "taxels within the pad face (|x| <= 10 mm, |y| <= 11 mm)",
                       number_text(t.pitch_mm) + " mm, which puts taxels " + number_text(reach_mm) +
                           " mm from the centre along x and y");
  }
}

}  // namespace

TactileGeometry sim_tactile_geometry(const TactileConfig& config) {
  const int64_t k = pattern_size(config.pattern, config.taxels);
  CRAFT_DEMAND(k >= 0,
               "sim_tactile_geometry: a validated sim.tactile (its taxels fit its pattern)");
  // [M, 2], shared by every pad.
  NdArray<float> layout({config.taxels, 2});
  size_t next = 0;
  const auto at = [&](double x, double y) {
    layout.data[next++] = static_cast<float>(x * config.pitch_mm);
    layout.data[next++] = static_cast<float>(y * config.pitch_mm);
  };
  if (config.pattern == TaxelPattern::kPlus) {
    at(0, 0);
    for (int64_t r = 1; r <= k; ++r) {
      const auto d = static_cast<double>(r);
      at(-d, 0);
      at(d, 0);
      at(0, -d);
      at(0, d);
    }
  } else {
    const double centre = 0.5 * static_cast<double>(k - 1);
    for (int64_t row = 0; row < k; ++row) {
      for (int64_t col = 0; col < k; ++col) {
        at(static_cast<double>(col) - centre, static_cast<double>(row) - centre);
      }
    }
  }
  std::vector<int64_t> shape{config.sensors, config.taxels};
  if (config.axes == 3) shape.push_back(3);
  return make_tactile_geometry(shape, layout, {}, "sim.tactile");
}

int SimConfig::substeps() const {
  return static_cast<int>(std::lround(1.0 / (control_rate_hz * physics_timestep_s)));
}

int64_t SimConfig::episode_steps(TorqueCondition condition) const {
  const bool retries = demonstrations.retry && condition == TorqueCondition::kInsufficient;
  return static_cast<int64_t>(
      std::lround((retries ? demonstrations.retry_episode_s : episode_s) * control_rate_hz));
}

std::string SimConfig::scene_path() const {
  return scene.empty() ? data_path("assets/unscrew.xml") : scene;
}

void SimConfig::validate(const std::string& source) const {
  if (!(physics_timestep_s > 0.0 && physics_timestep_s <= 0.001 + 1e-12)) {
    config_value_error(source, "sim.physics_timestep_s", "0 < value <= 0.001 (1 kHz or finer)",
                       std::to_string(physics_timestep_s));
  }
  demand_positive(source, "sim.control_rate_hz", control_rate_hz);
  const double ratio = 1.0 / (control_rate_hz * physics_timestep_s);
  if (std::abs(ratio - std::round(ratio)) > 1e-6) {
    config_value_error(source, "sim.control_rate_hz",
                       "a rate whose period is a whole number of physics steps",
                       std::to_string(control_rate_hz));
  }
  demand_positive(source, "sim.episode_s", episode_s);
  if (render_every_steps < 1) {
    config_value_error(source, "sim.render_every_steps", "an integer >= 1",
                       std::to_string(render_every_steps));
  }
  if (image_height < 8 || image_width < 8 || image_height > 2048 || image_width > 2048) {
    config_value_error(source, "sim.image_height/image_width", "8..2048 pixels",
                       std::to_string(image_height) + "x" + std::to_string(image_width));
  }
  for (const auto& cam : cameras) {
    if (cam.empty()) config_value_error(source, "sim.cameras", "non-empty camera names", "\"\"");
  }
  demand_range(source, "sim.breakaway_nm", breakaway_nm, 1e-3);
  demand_range(source, "sim.sufficient_ratio", sufficient_ratio, 1.0 + 1e-6);
  demand_range(source, "sim.insufficient_ratio", insufficient_ratio, 0.05);
  if (insufficient_ratio.hi >= 1.0) {
    config_value_error(source, "sim.insufficient_ratio", "hi < 1 (below the breakaway torque)",
                       std::to_string(insufficient_ratio.hi));
  }
  demand_range(source, "sim.running_ratio", running_ratio, 0.01);
  if (running_ratio.hi >= sufficient_ratio.lo) {
    config_value_error(source, "sim.running_ratio", "hi < sufficient_ratio.lo",
                       std::to_string(running_ratio.hi));
  }
  demand_range(source, "sim.motor_speed_rpm", motor_speed_rpm, 10.0);
  if (stall_torque_nm <= breakaway_nm.hi * sufficient_ratio.hi) {
    config_value_error(source, "sim.stall_torque_nm",
                       "above breakaway_nm.hi * sufficient_ratio.hi = " +
                           std::to_string(breakaway_nm.hi * sufficient_ratio.hi),
                       std::to_string(stall_torque_nm));
  }
  demand_positive(source, "sim.thread_pitch_mm", thread_pitch_mm);
  demand_positive(source, "sim.thread_length_mm", thread_length_mm);
  demand_range(source, "sim.friction_scale", friction_scale, 0.1);
  demand_range(source, "sim.slip_span_s", slip_span_s, 0.2);
  demand_within(source, "sim.screw_jitter_mm", screw_jitter_mm, 0.0, 5.0, "0..5");
  demand_within(source, "sim.demonstrations.perturbation_mm", demonstrations.perturbation_mm, 0.0,
                10.0, "0..10");
  demand_positive(source, "sim.demonstrations.perturbation_tau_s",
                  demonstrations.perturbation_tau_s);
  demand_within(source, "sim.demonstrations.drive_perturbation_mm",
                demonstrations.drive_perturbation_mm, 0.0, 1.5, "0..1.5 (the seat's radius)");
  if (demonstrations.reset_delay_s < 0) {
    config_value_error(source, "sim.demonstrations.reset_delay_s", ">= 0",
                       std::to_string(demonstrations.reset_delay_s));
  }
  demand_positive(source, "sim.demonstrations.retry_episode_s", demonstrations.retry_episode_s);
  demand_within(source, "sim.demonstrations.release_dwell_s", demonstrations.release_dwell_s, 0.0,
                5.0, "0..5 s");
  demand_within(source, "sim.demonstrations.grasp_settle_s", demonstrations.grasp_settle_s, 0.0,
                2.0, "0..2 s");
  demand_within(source, "sim.demonstrations.grasp_offset_mm", demonstrations.grasp_offset_mm, -8.0,
                8.0, "-8..8 mm (the head's radius)");
  validate_seat_loss(source, seat_loss);
  validate_skin(source, tactile);
  demand_range(source, "sim.tactile.baseline_ut", tactile.baseline_ut, 0.0);
  demand_positive(source, "sim.tactile.sa_kernel_mm", tactile.sa_kernel_mm);
  demand_positive(source, "sim.tactile.sa_saturation_ut", tactile.sa_saturation_ut);
  demand_positive(source, "sim.tactile.drift_tau_s", tactile.drift_tau_s);
  demand_positive(source, "sim.tactile.bandwidth_hz", tactile.bandwidth_hz);
  if (tactile.noise_ut < 0 || tactile.drift_ut < 0 || tactile.lsb_ut < 0 ||
      tactile.coupling_sigma < 0 || tactile.vibration_gain_ut < 0) {
    config_value_error(source, "sim.tactile",
                       "noise_ut, drift_ut, lsb_ut, coupling_sigma, "
                       "vibration_gain_ut >= 0",
                       "a negative value");
  }
}

SimConfig load_sim_config(const std::string& path, const std::vector<std::string>& overrides) {
  const Json json = load_config(path, overrides);
  return parse_fields<SimConfig>(JsonFields(json, "sim", path));
}

}  // namespace craft::sim
