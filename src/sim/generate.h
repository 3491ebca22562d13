#pragma once
// Scripted demonstrations and rollouts in the unscrew simulator: what `craft generate` and
// `craft rollout --policy scripted` run.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "datasets/episode.h"
#include "sim/sim_config.h"
#include "sim/unscrew_sim.h"

namespace craft::sim {

/// The outcome of one scripted episode.
struct ScriptedEpisodeRecord {
  int64_t index = 0;
  std::string file;  ///< episode file name (generation only)
  EpisodeRandomization randomization;
  bool success = false;  ///< screw out and in the tray at the end
  bool screw_out = false;
  bool screw_in_place = false;
  double duration_s = 0.0;
  double clutch_slip_s = 0.0;
  double skating_s = 0.0;        ///< time the bit skated on the head (sim::ClutchState)
  double torque_reset_s = -1.0;  ///< when the operator reset the torque (retry); -1: never
  std::array<int64_t, kNumAffordances> label_counts{};
  /// The members dataset.json writes as they are; to_json adds the rest.
  template <class V>
  void fields(V& v) {
    v("index", index);
    v("success", success);
    v("screw_out", screw_out);
    v("screw_in_place", screw_in_place);
    v("duration_s", duration_s);
    v("clutch_slip_s", clutch_slip_s);
    v("skating_s", skating_s);
  }
};
Json to_json(const ScriptedEpisodeRecord& record);

/// An episode holding only what every simulator recording shares: the root attributes
/// (sim, rates, torque condition, task) and the default tactile layout.
Episode sim_episode_header(const SimConfig& config, TorqueCondition condition);

/// Runs the scripted expert for one episode of config.episode_steps(condition). With `episode` it
/// also fills the recording (qpos, qvel, action, images, tactile with timestamps and layout,
/// labels). The recorded action is the expert's command; the plant gets its executed() action
/// (the two differ only with config.demonstrations.perturbation_mm).
ScriptedEpisodeRecord run_scripted_episode(UnscrewSim& sim, uint64_t seed,
                                           TorqueCondition condition, Episode* episode);

/// "sufficient", "insufficient" or "both" (alternating, starting with sufficient).
TorqueCondition condition_for_episode(const std::string& torque, int64_t index);

struct GenerateOptions {
  std::string out_dir;
  int64_t episodes = 0;
  std::string torque = "both";
  uint64_t seed = 0;
  int workers = 1;
  int image_gzip_level = 1;
  bool progress = true;
  std::string config_source;  ///< for dataset.json
};

struct GenerateSummary {
  std::vector<ScriptedEpisodeRecord> records;
  double wall_s = 0.0;
  double simulated_s = 0.0;
  int64_t bytes_on_disk = 0;
};

/// Writes DIR/episode_000000.hdf5 ... and DIR/dataset.json. Episode i uses derive_seed(seed, i),
/// so the files do not depend on the worker count.
GenerateSummary generate_dataset(const SimConfig& config, const GenerateOptions& options);

struct RolloutOptions {
  std::string out_dir;
  int64_t rollouts = 1;
  TorqueCondition torque = TorqueCondition::kSufficient;
  uint64_t seed = 0;
  int workers = 1;
  bool progress = true;
};

/// What scripted-expert rollouts gave: summary.json.
struct ScriptedRolloutSummary {
  TorqueCondition torque = TorqueCondition::kSufficient;
  uint64_t seed = 0;
  double success_rate = 0.0;
  double screw_out_rate = 0.0;
  SimConfig config;
  std::vector<ScriptedEpisodeRecord> records;  ///< one per rollout
};
Json to_json(const ScriptedRolloutSummary& summary);

/// Scripted-expert rollouts; writes DIR/summary.json and returns what it holds.
ScriptedRolloutSummary run_scripted_rollouts(const SimConfig& config,
                                             const RolloutOptions& options);

/// MuJoCo's version string ("2.2.2").
std::string mujoco_version();

}  // namespace craft::sim
