#pragma once
// The policy around the ACT network (LeRobot's ACTPolicy / ACT split): normalisation in and
// out, image preprocessing, and select_action() with an action queue or ACT's temporal
// ensembling. The network (models/act.h) sees normalised tensors only.

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "models/act.h"
#include "policy/normalization.h"
#include "policy/policy_config.h"

namespace craft {
class WorkerThread;
}

namespace craft::policy {

/// ACT's temporal ensembling, computed online as LeRobot's ACTTemporalEnsembler: after n
/// queries, step t's action is sum_i w_i * a_i / sum_i w_i over the chunks that cover t,
/// i = 0 for the oldest, w_i = exp(-coeff * i). Unlike ACT's offline version, predictions
/// with a component exactly 0 are kept. The counts are shared across the batch, so every
/// batch element must start its episode together.
class TemporalEnsembler {
 public:
  TemporalEnsembler(double coeff, int64_t chunk_size);
  void reset();
  /// chunk [B, k, A], predicted at this step -> this step's action [B, A].
  torch::Tensor update(const torch::Tensor& chunk);
  /// The running averages of the steps after the last update()'s, batch element 0, into `out`
  /// [max_steps, A] float; returns how many (at most max_steps).
  int64_t ahead(float* out, int64_t max_steps) const;

 private:
  int64_t chunk_size_;
  torch::Tensor weights_;         ///< [k] exp(-coeff * i), double
  torch::Tensor weights_cumsum_;  ///< [k]
  torch::Tensor ensembled_;       ///< [B, k', A] running averages of the steps ahead
  torch::Tensor counts_;          ///< [k'] int64: chunks averaged into each step
};

/// The statistics as buffers, so that they travel in every checkpoint with the weights.
class PolicyNormalizerImpl : public torch::nn::Module {
 public:
  explicit PolicyNormalizerImpl(const models::ActOptions& options);
  void set_stats(const NormStats& stats);
  NormStats stats() const;
  torch::Tensor qpos_mean, qpos_std, qvel_mean, qvel_std, action_mean, action_std;
  torch::Tensor sa_mean, sa_std;  ///< [sa_sensors]
};
TORCH_MODULE(PolicyNormalizer);

/// What a checkpoint holds: the network ("model.*") and its statistics ("normalizer.*").
class ActPolicyModuleImpl : public torch::nn::Module {
 public:
  explicit ActPolicyModuleImpl(const models::ActOptions& options);
  models::Act model{nullptr};
  PolicyNormalizer normalizer{nullptr};
};
TORCH_MODULE(ActPolicyModule);

/// One time step as the robot or the simulator gives it (raw units, batch of one).
struct PolicyObservation {
  /// Per camera, in model.cameras order: uint8 RGB [H0, W0, 3], any size (cropped
  /// and resized as model.image_crops and image_height/width say).
  std::vector<torch::Tensor> images;
  torch::Tensor qpos;        ///< [qpos_dim] rad
  torch::Tensor qvel;        ///< [qvel_dim] rad/s (when model.qvel_dim > 0)
  torch::Tensor sa;          ///< [sa_sensors, Hs, Ws] SA pressure images, uT/mm^2 (when used)
  torch::Tensor affordance;  ///< [3] estimator probabilities (when model.affordance_token)
};

/// uint8 [..., H0, W0, 3] RGB -> float [..., 3, H, W], cropped and resized (normalization.h
/// resize_rgb), /255, ImageNet mean/std.
torch::Tensor preprocess_images(const torch::Tensor& images_u8, int64_t height, int64_t width,
                                const models::ImageCrop& crop = {});

/// raw -> (raw - mean) / std along the last dimension.
torch::Tensor normalize_features(const torch::Tensor& raw, const torch::Tensor& mean,
                                 const torch::Tensor& std);

class ActPolicy {
 public:
  /// `device`: "cpu" or "cuda" (resolve_device first).
  ActPolicy(const models::ActOptions& model, const PolicyConfig& config,
            const std::string& device = "cpu");
  ~ActPolicy();
  ActPolicy(const ActPolicy&) = delete;
  ActPolicy& operator=(const ActPolicy&) = delete;

  /// Forgets the action queue and the ensembler (call at every episode start). A prefetch
  /// query in flight is waited for and dropped.
  void reset();
  /// The action to execute now, [action_dim] raw units (CPU float). With
  /// policy.prefetch_steps, the step that empties the queue waits for the background query
  /// only if it has not finished yet; with policy.hold_first_query, the first
  /// prefetch_steps steps after reset() return the first step's qpos while the first query
  /// runs. The observation's tensors are not retained.
  torch::Tensor select_action(const PolicyObservation& observation);
  /// The actions planned after the last select_action()'s, raw units, into `out`
  /// [max_steps, action_dim]: the rest of the action queue, or with temporal ensembling the
  /// ensemble's averages of the steps ahead so far. Returns their count (at most max_steps).
  int64_t planned_actions(float* out, int64_t max_steps) const;
  /// One query: the chunk for the steps from now, [k, action_dim] raw units (CPU float).
  torch::Tensor predict_chunk(const PolicyObservation& observation);
  /// The network's normalised inputs for one observation (batch of one, on the device).
  models::ActInputs make_inputs(const PolicyObservation& observation) const;

  /// Calls reset() first: the queue, the ensemble and a prefetch query in flight all hold
  /// the old statistics' actions.
  void set_stats(const NormStats& stats);
  NormStats stats() const { return module_->normalizer->stats(); }
  /// The weights; with policy.prefetch_steps, change them only after reset(), when no
  /// background query reads them.
  ActPolicyModule& module() { return module_; }
  models::Act& network() { return module_->model; }
  const models::ActOptions& model_options() const { return module_->model->options; }
  const PolicyConfig& config() const { return config_; }

  /// Weights and statistics as one named-tensor file (models/state_dict.h).
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  torch::Tensor normalized_chunk(const models::ActInputs& inputs);  ///< [1, k, A]
  /// Normalised [..., A] network actions -> raw absolute targets (CPU), adding the query's
  /// `qpos` [qpos_dim] when policy.action_frame is "relative".
  torch::Tensor absolute_actions(const torch::Tensor& actions, const torch::Tensor& qpos) const;
  /// Starts the query for `observation` on the worker; its chunk lands in prefetched_.
  void start_prefetch(const PolicyObservation& observation);

  PolicyConfig config_;
  torch::Device device_;
  ActPolicyModule module_{nullptr};
  TemporalEnsembler ensembler_;
  std::deque<torch::Tensor> queue_;       ///< raw absolute [A] actions still to execute
  std::unique_ptr<WorkerThread> worker_;  ///< policy.prefetch_steps > 0 only
  torch::Tensor prefetched_;              ///< [k, A] the worker's chunk, once it is done
  /// [A] policy.hold_first_query: the pose held while the first query runs; defined until
  /// that query's chunk, which starts at index 0, is queued.
  torch::Tensor hold_pose_;
  int64_t hold_steps_left_ = 0;
};

}  // namespace craft::policy
