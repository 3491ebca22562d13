#include "sim/sim_config.h"

#include <cmath>
#include <sstream>

#include "core/fs.h"

namespace craft::sim {
namespace {

void get_range(JsonFields& f, const char* key, Range& out) {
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

Json range_json(const Range& r) {
  return Json::array({r.lo, r.hi});
}

void demand_positive(const std::string& source, const std::string& path, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    config_value_error(source, path, "a finite value > 0", std::to_string(value));
  }
}

void demand_range(const std::string& source, const std::string& path, const Range& r,
                  double min_lo) {
  if (!(r.lo >= min_lo) || !(r.hi >= r.lo) || !std::isfinite(r.hi)) {
    config_value_error(source, path, "[lo, hi] with " + std::to_string(min_lo) + " <= lo <= hi",
                       "[" + std::to_string(r.lo) + ", " + std::to_string(r.hi) + "]");
  }
}

TactileConfig tactile_from_json(JsonFields f) {
  TactileConfig c;
  f.get("rate_hz", c.rate_hz);
  get_range(f, "baseline_ut", c.baseline_ut);
  f.get("sa_gain_ut_per_n", c.sa_gain_ut_per_n);
  f.get("sa_kernel_mm", c.sa_kernel_mm);
  f.get("sa_saturation_ut", c.sa_saturation_ut);
  f.get("shear_gain_ut_per_n", c.shear_gain_ut_per_n);
  f.get("vibration_gain_ut", c.vibration_gain_ut);
  f.get("coupling_sigma", c.coupling_sigma);
  f.get("noise_ut", c.noise_ut);
  f.get("drift_ut", c.drift_ut);
  f.get("drift_tau_s", c.drift_tau_s);
  f.get("lsb_ut", c.lsb_ut);
  f.get("bandwidth_hz", c.bandwidth_hz);
  f.finish();
  return c;
}

Json tactile_json(const TactileConfig& c) {
  return Json{{"rate_hz", c.rate_hz},
              {"baseline_ut", range_json(c.baseline_ut)},
              {"sa_gain_ut_per_n", c.sa_gain_ut_per_n},
              {"sa_kernel_mm", c.sa_kernel_mm},
              {"sa_saturation_ut", c.sa_saturation_ut},
              {"shear_gain_ut_per_n", c.shear_gain_ut_per_n},
              {"vibration_gain_ut", c.vibration_gain_ut},
              {"coupling_sigma", c.coupling_sigma},
              {"noise_ut", c.noise_ut},
              {"drift_ut", c.drift_ut},
              {"drift_tau_s", c.drift_tau_s},
              {"lsb_ut", c.lsb_ut},
              {"bandwidth_hz", c.bandwidth_hz}};
}

DemoConfig demo_from_json(JsonFields f) {
  DemoConfig c;
  f.get("perturbation_mm", c.perturbation_mm);
  f.get("perturbation_tau_s", c.perturbation_tau_s);
  f.get("drive_perturbation_mm", c.drive_perturbation_mm);
  f.get("retry", c.retry);
  f.get("reset_delay_s", c.reset_delay_s);
  f.get("retry_episode_s", c.retry_episode_s);
  f.get("release_dwell_s", c.release_dwell_s);
  f.get("grasp_settle_s", c.grasp_settle_s);
  f.get("grasp_offset_mm", c.grasp_offset_mm);
  f.finish();
  return c;
}

Json demo_json(const DemoConfig& c) {
  return Json{{"perturbation_mm", c.perturbation_mm},
              {"perturbation_tau_s", c.perturbation_tau_s},
              {"drive_perturbation_mm", c.drive_perturbation_mm},
              {"retry", c.retry},
              {"reset_delay_s", c.reset_delay_s},
              {"retry_episode_s", c.retry_episode_s},
              {"release_dwell_s", c.release_dwell_s},
              {"grasp_settle_s", c.grasp_settle_s},
              {"grasp_offset_mm", c.grasp_offset_mm}};
}

}  // namespace

int SimConfig::substeps() const {
  return static_cast<int>(std::lround(1.0 / (control_rate_hz * physics_timestep_s)));
}

int64_t SimConfig::episode_steps(TorqueCondition condition) const {
  const bool retries = demo.retry && condition == TorqueCondition::kInsufficient;
  return static_cast<int64_t>(
      std::lround((retries ? demo.retry_episode_s : episode_s) * control_rate_hz));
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
  if (screw_jitter_mm < 0 || screw_jitter_mm > 5.0) {
    config_value_error(source, "sim.screw_jitter_mm", "0..5", std::to_string(screw_jitter_mm));
  }
  if (demo.perturbation_mm < 0 || demo.perturbation_mm > 10.0) {
    config_value_error(source, "sim.demo.perturbation_mm", "0..10",
                       std::to_string(demo.perturbation_mm));
  }
  demand_positive(source, "sim.demo.perturbation_tau_s", demo.perturbation_tau_s);
  if (demo.drive_perturbation_mm < 0 || demo.drive_perturbation_mm > 1.5) {
    config_value_error(source, "sim.demo.drive_perturbation_mm", "0..1.5 (the seat's radius)",
                       std::to_string(demo.drive_perturbation_mm));
  }
  if (demo.reset_delay_s < 0) {
    config_value_error(source, "sim.demo.reset_delay_s", ">= 0",
                       std::to_string(demo.reset_delay_s));
  }
  demand_positive(source, "sim.demo.retry_episode_s", demo.retry_episode_s);
  if (demo.release_dwell_s < 0 || demo.release_dwell_s > 5.0) {
    config_value_error(source, "sim.demo.release_dwell_s", "0..5 s",
                       std::to_string(demo.release_dwell_s));
  }
  if (demo.grasp_settle_s < 0 || demo.grasp_settle_s > 2.0) {
    config_value_error(source, "sim.demo.grasp_settle_s", "0..2 s",
                       std::to_string(demo.grasp_settle_s));
  }
  if (std::abs(demo.grasp_offset_mm) > 8.0) {
    config_value_error(source, "sim.demo.grasp_offset_mm", "-8..8 mm (the head's radius)",
                       std::to_string(demo.grasp_offset_mm));
  }
  if (tactile.rate_hz < 400.0 || tactile.rate_hz > 20000.0) {
    config_value_error(source, "sim.tactile.rate_hz", "400..20000 Hz (>= 400 Hz is required)",
                       std::to_string(tactile.rate_hz));
  }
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

SimConfig sim_config_from_json(JsonFields f) {
  SimConfig c;
  f.get("scene", c.scene);
  f.get("physics_timestep_s", c.physics_timestep_s);
  f.get("control_rate_hz", c.control_rate_hz);
  f.get("episode_s", c.episode_s);
  f.get("image_height", c.image_height);
  f.get("image_width", c.image_width);
  f.get("cameras", c.cameras);
  f.get("render", c.render);
  f.get("render_every_steps", c.render_every_steps);
  get_range(f, "breakaway_nm", c.breakaway_nm);
  get_range(f, "sufficient_ratio", c.sufficient_ratio);
  get_range(f, "insufficient_ratio", c.insufficient_ratio);
  get_range(f, "running_ratio", c.running_ratio);
  get_range(f, "motor_speed_rpm", c.motor_speed_rpm);
  f.get("stall_torque_nm", c.stall_torque_nm);
  f.get("thread_pitch_mm", c.thread_pitch_mm);
  f.get("thread_length_mm", c.thread_length_mm);
  get_range(f, "friction_scale", c.friction_scale);
  get_range(f, "slip_span_s", c.slip_span_s);
  f.get("screw_jitter_mm", c.screw_jitter_mm);
  f.get("screw_yaw_jitter_deg", c.screw_yaw_jitter_deg);
  f.get("screw_recess", c.screw_recess);
  f.get("firm_grip", c.firm_grip);
  f.get("lighting_jitter", c.lighting_jitter);
  f.get("texture_jitter", c.texture_jitter);
  if (f.has("tactile")) c.tactile = tactile_from_json(f.object("tactile"));
  if (f.has("demo")) c.demo = demo_from_json(f.object("demo"));
  f.finish();
  c.validate(f.source());
  return c;
}

Json to_json(const SimConfig& c) {
  return Json{{"scene", c.scene},
              {"physics_timestep_s", c.physics_timestep_s},
              {"control_rate_hz", c.control_rate_hz},
              {"episode_s", c.episode_s},
              {"image_height", c.image_height},
              {"image_width", c.image_width},
              {"cameras", c.cameras},
              {"render", c.render},
              {"render_every_steps", c.render_every_steps},
              {"breakaway_nm", range_json(c.breakaway_nm)},
              {"sufficient_ratio", range_json(c.sufficient_ratio)},
              {"insufficient_ratio", range_json(c.insufficient_ratio)},
              {"running_ratio", range_json(c.running_ratio)},
              {"motor_speed_rpm", range_json(c.motor_speed_rpm)},
              {"stall_torque_nm", c.stall_torque_nm},
              {"thread_pitch_mm", c.thread_pitch_mm},
              {"thread_length_mm", c.thread_length_mm},
              {"friction_scale", range_json(c.friction_scale)},
              {"slip_span_s", range_json(c.slip_span_s)},
              {"screw_jitter_mm", c.screw_jitter_mm},
              {"screw_yaw_jitter_deg", c.screw_yaw_jitter_deg},
              {"screw_recess", c.screw_recess},
              {"firm_grip", c.firm_grip},
              {"lighting_jitter", c.lighting_jitter},
              {"texture_jitter", c.texture_jitter},
              {"tactile", tactile_json(c.tactile)},
              {"demo", demo_json(c.demo)}};
}

SimConfig load_sim_config(const std::string& path, const std::vector<std::string>& overrides) {
  const Json json = load_config(path, overrides);
  return sim_config_from_json(JsonFields(json, "sim", path));
}

}  // namespace craft::sim
