#pragma once
// The policy's training samples: for control step t of an episode, the camera frames (resized
// to the model's size), qpos, qvel, both sensors' SA pressure images, the affordance as one-hot
// z (the label, or the estimator's filtered state), and the action chunk a_t..a_{t+k-1}. As ACT
// (act/utils.py), steps past the episode end are padded with raw zeros and flagged in is_pad; every
// frame is a sample (LeRobot's sampling; ACT draws one random frame per episode per "epoch").
//
// Decoded episodes stay in memory while they fit in data.cache_mb (least recently used ones
// are dropped beyond it), so an epoch reads each file once when the set fits.

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "models/act.h"
#include "policy/normalization.h"
#include "policy/policy_config.h"
#include "signals/tactile.h"

namespace craft::datasets {

/// One decoded episode, laid out for sampling.
struct PolicyEpisode {
  std::string path;
  int64_t num_steps = 0;
  std::vector<uint8_t> images;  ///< [T, cameras, H, W, 3] RGB at the model's size
  std::vector<float> qpos;      ///< [T, qpos_dim]
  std::vector<float> qvel;      ///< [T, qvel_dim] (qvel_dim > 0)
  std::vector<float> action;    ///< [T, action_dim]
  std::vector<float> sa;        ///< [T, sa_sensors, Hs, Ws] (sa_sensors > 0)
  std::vector<uint8_t> labels;  ///< [T] affordance (affordance_token)
  int64_t bytes() const;
};

/// Reads `path` and prepares what `model` consumes. Error names the file and what is
/// missing or mis-sized (a camera, qpos width, tactile data, labels).
PolicyEpisode load_policy_episode(const std::string& path, const models::ActOptions& model,
                                  const signals::TactileTransformConfig& tactile,
                                  bool with_images = true);

/// `model` with what its config leaves to the data filled in from the dataset `files` of
/// `robot` (dataset_robot): qpos_dim, qvel_dim and action_dim kFromData become the robot's
/// joint and action counts, cameras ["*"] its camera names, and sa_sensors kSaSensorsFromData
/// the number of SA images data.tactile makes of their skin. Error naming the dataset when it
/// has no tactile data or mixes skins.
models::ActOptions resolve_model_from_data(models::ActOptions model,
                                           const std::vector<std::string>& files,
                                           const policy::PolicyDataConfig& data,
                                           const RobotDescription& robot);

/// Error "<dataset>: model.<field>: expected ... (the data's robot: ...), found ..." unless the
/// resolved model's counts and cameras are the robot's, and, for relative actions or a held
/// first query (which take qpos as a command), its commands are its joints in their order.
void check_policy_fits_robot(const policy::PolicyRunConfig& config, const RobotDescription& robot,
                             const std::string& dataset);

class PolicyDataset {
 public:
  /// `files`: episode paths (one side of the split). Lengths are read up front (no images).
  /// `relative_actions` (policy.action_frame "relative"): chunk targets a_{t+j} - q_t.
  PolicyDataset(std::vector<std::string> files, const models::ActOptions& model,
                const policy::PolicyDataConfig& data, bool relative_actions = false);

  int64_t num_samples() const { return total_steps_; }
  int64_t num_episodes() const { return static_cast<int64_t>(files_.size()); }
  /// (episode index, step) of sample i.
  std::pair<int64_t, int64_t> locate(int64_t sample) const;

  /// ACT's statistics over every frame of these episodes (images are not read). Relative
  /// actions: over every valid (t, j) chunk target a_{t+j} - q_t.
  policy::NormStats compute_stats() const;

  /// Normalised network inputs for samples `indices`, with actions and is_pad, on `device`.
  models::ActInputs batch(const std::vector<int64_t>& indices, const policy::NormStats& stats,
                          const torch::Device& device = torch::kCPU);

  /// Per-episode z [T] for the affordance token in place of the episodes' labels (the
  /// estimator's filtered states, data.affordance_from "estimator"), in `files` order. Error
  /// when a length differs from its episode's.
  void set_affordance_states(std::vector<std::vector<uint8_t>> states);

  /// The decoded episode, from the cache when it is there.
  const PolicyEpisode& episode(int64_t index);
  int64_t cached_bytes() const { return cached_bytes_; }

 private:
  /// Writes the valid steps of step t's chunk as a_{t+j} - q_t, [valid, action_dim], to `out`
  /// (room for [chunk_size, action_dim]); returns valid = min(chunk_size, T - t).
  int64_t relative_chunk(const PolicyEpisode& ep, int64_t t, float* out) const;

  std::vector<std::string> files_;
  models::ActOptions model_;
  policy::PolicyDataConfig data_;
  bool relative_actions_ = false;
  signals::TactileTransformConfig tactile_;
  std::vector<int64_t> starts_;  ///< first sample index of each episode, plus the total
  std::vector<std::vector<uint8_t>> affordance_states_;  ///< empty = the labels
  int64_t total_steps_ = 0;
  std::map<int64_t, std::shared_ptr<PolicyEpisode>> cache_;
  std::list<int64_t> lru_;  ///< most recent first
  int64_t cached_bytes_ = 0;
  std::shared_ptr<PolicyEpisode> uncached_;  ///< the last episode read when it did not fit
  bool warned_cache_full_ = false;
};

}  // namespace craft::datasets
