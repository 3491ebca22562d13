#include "sim/generate.h"

#include <mujoco/mujoco.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "core/fs.h"
#include "core/progress.h"
#include "recorder/record_episode.h"
#include "sim/parallel.h"
#include "sim/recovery.h"
#include "sim/scripted_expert.h"

namespace craft::sim {
namespace {

std::string episode_name(int64_t index) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "episode_%06lld.hdf5", static_cast<long long>(index));
  return buf;
}

int64_t file_size(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : 0;
}

Json randomization_json(const EpisodeRandomization& r) {
  return Json{{"seed", r.seed},
              {"torque", torque_condition_name(r.condition)},
              {"breakaway_nm", r.breakaway_nm},
              {"clutch_nm", r.clutch_nm},
              {"running_nm", r.running_nm},
              {"motor_rpm", r.motor_rpm},
              {"friction_scale", r.friction_scale},
              {"screw_offset_mm", {r.screw_offset_mm[0], r.screw_offset_mm[1]}},
              {"screw_yaw_deg", r.screw_yaw_deg},
              {"light_scale", r.light_scale}};
}

}  // namespace

std::string mujoco_version() {
  const int v = mj_version();
  return std::to_string(v / 100) + "." + std::to_string((v / 10) % 10) + "." +
         std::to_string(v % 10);
}

Json to_json(const ScriptedEpisodeRecord& r) {
  Json j = write_fields(r);
  j["label_counts"] = counts_by_affordance(r.label_counts);
  j["randomization"] = randomization_json(r.randomization);
  if (!r.file.empty()) j["file"] = r.file;
  if (r.torque_reset_s >= 0.0) j["torque_reset_s"] = r.torque_reset_s;
  return j;
}

TorqueCondition condition_for_episode(const std::string& torque, int64_t index) {
  if (torque == "both") {
    return index % 2 == 0 ? TorqueCondition::kSufficient : TorqueCondition::kInsufficient;
  }
  return parse_torque_condition(torque, "torque");
}

Episode sim_episode_header(const SimConfig& config, TorqueCondition condition) {
  Episode ep;
  ep.sim = true;
  ep.control_rate_hz = config.control_rate_hz;
  ep.tactile_rate_hz = config.tactile.rate_hz;
  ep.torque_condition = torque_condition_name(condition);
  ep.task = "unscrew";
  ep.joint_names = UnscrewSim::action_names();
  // Every simulated pad has the same layout: [M, 2].
  const TactileGeometry skin = sim_tactile_geometry(config.tactile);
  ep.tactile_layout_mm = NdArray<float>({skin.taxels, 2});
  std::copy_n(skin.layout_mm.begin(), ep.tactile_layout_mm.data.size(),
              ep.tactile_layout_mm.data.begin());
  ep.tactile.shape = skin.sample_shape();
  ep.tactile.shape.insert(ep.tactile.shape.begin(), 0);
  return ep;
}

namespace {
/// Applies SimTruth::relabel_failure_steps to the labels before step k (step 0 stays no-contact).
void relabel_skate(const SimTruth& truth, size_t k, std::vector<uint8_t>& labels) {
  const auto n = std::min(static_cast<size_t>(truth.relabel_failure_steps), k - 1);
  std::fill(labels.begin() + static_cast<std::ptrdiff_t>(k - n),
            labels.begin() + static_cast<std::ptrdiff_t>(k),
            static_cast<uint8_t>(Affordance::kFailure));
}
}  // namespace

ScriptedEpisodeRecord run_scripted_episode(UnscrewSim& sim, uint64_t seed,
                                           TorqueCondition condition, Episode* episode) {
  const SimConfig& cfg = sim.config();
  const int64_t steps = cfg.episode_steps(condition);
  const bool retry = cfg.demonstrations.retry && condition == TorqueCondition::kInsufficient;
  double safe_since_s = -1.0;
  const Observation* obs = &sim.reset(seed, condition);
  ScriptedExpert expert(sim, derive_seed(seed, 7));
  ScriptedEpisodeRecord rec;
  rec.randomization = sim.randomization();
  if (episode) {
    Episode& ep = *episode;
    ep = sim_episode_header(cfg, condition);
    ep.qpos = NdArray<float>({steps, kActionDim});
    ep.qvel = NdArray<float>({steps, kActionDim});
    ep.action = NdArray<float>({steps, kActionDim});
    for (const auto& [name, image] : obs->images) {
      ep.images[name] = NdArray<uint8_t>({steps, image.dim(0), image.dim(1), 3});
    }
    ep.t.resize(steps);
    const double episode_s = static_cast<double>(steps) / cfg.control_rate_hz;
    ep.tactile.data.reserve(
        static_cast<size_t>((episode_s * cfg.tactile.rate_hz + 2) *
                            sim_tactile_geometry(cfg.tactile).values_per_sample()));
  }
  std::vector<uint8_t> labels(static_cast<size_t>(steps));
  for (int64_t k = 0; k < steps; ++k) {
    // The operator of a retrying demonstration resets the torque once the arm has held the
    // safe pose for the reset delay (as the closed loop's operator does after a recovery).
    if (retry && rec.torque_reset_s < 0.0 && expert.holding_safe_pose(obs->t_s)) {
      if (safe_since_s < 0.0) safe_since_s = obs->t_s;
      if (obs->t_s - safe_since_s >= cfg.demonstrations.reset_delay_s) {
        sim.set_torque_condition(TorqueCondition::kSufficient);
        expert.restart(sim);
        rec.torque_reset_s = obs->t_s;
      }
    }
    const Action action = expert.act(sim);
    const auto label = static_cast<uint8_t>(k == 0 ? Affordance::kNoContact : sim.truth().label);
    labels[static_cast<size_t>(k)] = label;
    if (k > 0) relabel_skate(sim.truth(), static_cast<size_t>(k), labels);
    if (episode) {
      Episode& ep = *episode;
      std::copy(obs->qpos.begin(), obs->qpos.end(), ep.qpos.row(k));
      std::copy(obs->qvel.begin(), obs->qvel.end(), ep.qvel.row(k));
      std::copy(action.begin(), action.end(), ep.action.row(k));
      for (const auto& [name, image] : obs->images) {
        std::copy(image.data.begin(), image.data.end(), ep.images[name].row(k));
      }
      ep.tactile.data.insert(ep.tactile.data.end(), obs->tactile.begin(), obs->tactile.end());
      ep.tactile_t.insert(ep.tactile_t.end(), obs->tactile_t.begin(), obs->tactile_t.end());
      ep.t[k] = static_cast<double>(k) / cfg.control_rate_hz;
    }
    if (k + 1 < steps) obs = &sim.step(expert.executed());
  }
  for (uint8_t label : labels) ++rec.label_counts[label];
  if (episode) {
    episode->tactile.shape[0] = static_cast<int64_t>(episode->tactile_t.size());
    episode->labels = std::move(labels);
  }
  rec.duration_s = static_cast<double>(steps) / cfg.control_rate_hz;
  rec.screw_out = sim.screw_out();
  rec.screw_in_place = sim.screw_in_place();
  rec.success = sim.task_success();
  rec.clutch_slip_s = sim.truth().clutch_slip_s;
  rec.skating_s = sim.truth().skating_s;
  return rec;
}

GenerateSummary generate_dataset(const SimConfig& config, const GenerateOptions& options) {
  if (options.episodes < 1) {
    throw OptionError("episodes",
                      "expected a count >= 1, found " + std::to_string(options.episodes));
  }
  if (options.workers < 1) {
    throw OptionError("workers", "expected >= 1, found " + std::to_string(options.workers));
  }
  if (options.torque != "both") parse_torque_condition(options.torque, "torque");
  make_dirs(options.out_dir);
  GenerateSummary summary;
  summary.records.resize(static_cast<size_t>(options.episodes));
  Progress progress("generate", options.episodes, "episode", options.progress);
  const auto start = std::chrono::steady_clock::now();
  run_parallel(config, options.episodes, options.workers, progress,
               [&](UnscrewSim& sim, int, int64_t i) {
                 Episode episode;
                 const TorqueCondition condition = condition_for_episode(options.torque, i);
                 ScriptedEpisodeRecord rec = run_scripted_episode(
                     sim, derive_seed(options.seed, static_cast<uint64_t>(i)), condition, &episode);
                 rec.index = i;
                 rec.file = episode_name(i);
                 recorder::record_episode(options.out_dir + "/" + rec.file, episode,
                                          options.image_gzip_level);
                 summary.records[static_cast<size_t>(i)] = rec;
               });
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int64_t counts[2] = {0, 0};
  int64_t successes[2] = {0, 0};
  Json files = Json::array();
  for (const auto& rec : summary.records) {
    const int c = static_cast<int>(rec.randomization.condition);
    ++counts[c];
    successes[c] += rec.success ? 1 : 0;
    summary.simulated_s += rec.duration_s;
    summary.bytes_on_disk += file_size(options.out_dir + "/" + rec.file);
    files.push_back(to_json(rec));
  }
  Json dataset{{"format", "craft-sim-dataset"},
               {"version", 1},
               {"task", "unscrew"},
               {"seed", options.seed},
               {"episodes", options.episodes},
               {"torque", options.torque},
               {"counts", {{"sufficient", counts[0]}, {"insufficient", counts[1]}}},
               {"task_successes", {{"sufficient", successes[0]}, {"insufficient", successes[1]}}},
               {"images", config.render},
               {"image_gzip_level", options.image_gzip_level},
               {"config_source", options.config_source},
               {"config", to_json(config)},
               {"versions",
                {{"craft", CRAFT_VERSION},
                 {"mujoco", mujoco_version()},
                 {"craft_format", kCraftFormatVersion}}},
               {"simulated_s", summary.simulated_s},
               {"bytes_on_disk", summary.bytes_on_disk},
               {"episodes_detail", files}};
  write_json_atomic(options.out_dir + "/dataset.json", dataset);
  // The robot's recovery travels with its data, so that export finds it as it would a user's.
  write_file_atomic(options.out_dir + "/" + kDatasetRecoveryFile,
                    read_file(default_recovery_path()));
  return summary;
}

Json to_json(const ScriptedRolloutSummary& s) {
  Json records = Json::array();
  for (const auto& record : s.records) records.push_back(to_json(record));
  return {{"policy", "scripted"},
          {"torque", torque_condition_name(s.torque)},
          {"rollouts", s.records.size()},
          {"seed", s.seed},
          {"success_rate", s.success_rate},
          {"screw_out_rate", s.screw_out_rate},
          {"config", to_json(s.config)},
          {"versions", {{"craft", CRAFT_VERSION}, {"mujoco", mujoco_version()}}},
          {"records", records}};
}

ScriptedRolloutSummary run_scripted_rollouts(const SimConfig& config,
                                             const RolloutOptions& options) {
  if (options.rollouts < 1) {
    throw OptionError("rollouts",
                      "expected a count >= 1, found " + std::to_string(options.rollouts));
  }
  make_dirs(options.out_dir);
  ScriptedRolloutSummary summary;
  summary.torque = options.torque;
  summary.seed = options.seed;
  summary.config = config;
  summary.records.resize(static_cast<size_t>(options.rollouts));
  Progress progress("rollout", options.rollouts, "rollout", options.progress);
  run_parallel(
      config, options.rollouts, options.workers, progress, [&](UnscrewSim& sim, int, int64_t i) {
        ScriptedEpisodeRecord rec = run_scripted_episode(
            sim, derive_seed(options.seed, static_cast<uint64_t>(i)), options.torque, nullptr);
        rec.index = i;
        summary.records[static_cast<size_t>(i)] = rec;
      });
  int64_t successes = 0, out = 0;
  for (const auto& rec : summary.records) {
    successes += rec.success ? 1 : 0;
    out += rec.screw_out ? 1 : 0;
  }
  const double n = static_cast<double>(options.rollouts);
  summary.success_rate = static_cast<double>(successes) / n;
  summary.screw_out_rate = static_cast<double>(out) / n;
  write_json_atomic(options.out_dir + "/summary.json", to_json(summary));
  return summary;
}

}  // namespace craft::sim
