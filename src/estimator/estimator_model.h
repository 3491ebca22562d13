#pragma once
// The estimator network behind one interface (cwt_cnn or seq_mlp, chosen by the config), and
// the online estimator for the streaming path: tactile samples in, filtered affordance out.

#include <torch/nn/module.h>
#include <torch/types.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "estimator/online_filter.h"
#include "signals/tactile.h"

namespace craft {

struct EstimatorNet {
  std::shared_ptr<torch::nn::Module> module;
  /// [B, sample_shape...] -> logits [B, 3].
  std::function<torch::Tensor(const torch::Tensor&)> forward;
  /// Per-channel (and, for scalograms, per-row) input standardisation from training data
  /// [N, sample_shape...].
  std::function<void(const torch::Tensor& samples)> fit_normalization;
  std::vector<int64_t> sample_shape;
  EstimatorInput input = EstimatorInput::kScalograms;
};

/// Builds the network for samples of `sample_shape` ([C, F, W] or [C, L]).
EstimatorNet make_estimator_net(const EstimatorModelConfig& config,
                                const std::vector<int64_t>& sample_shape);

EstimatorInput estimator_input_for(const EstimatorModelConfig& config);

/// Softmax probabilities [T][3] of samples [T, sample...], in batches, no-grad, eval mode.
std::vector<std::array<float, kNumAffordances>> estimator_probabilities(
    EstimatorNet& net, const EstimatorSamples& samples, int64_t batch_size = 256);

/// The skin a run folder's run.json records (kRunTactileGeometryKey), validated; the paper's
/// when it records none.
TactileGeometry recorded_tactile_geometry(const std::string& run_dir);
/// The same from a loaded run.json; `source` names it in errors.
TactileGeometry recorded_tactile_geometry(const Json& run, const std::string& source);

/// A trained estimator run, ready for a robot: push each control step's new tactile samples,
/// get the filtered affordance. Not thread-safe; one per robot.
class OnlineEstimator {
 public:
  /// Loads `run_dir`/config.json and the checkpoint (best.pt unless `checkpoint` names
  /// another file) for a sensor at `tactile_rate_hz`, of the skin run.json records (the
  /// paper's when it records none). Error when that rate gives another input shape than the
  /// run was trained on.
  OnlineEstimator(const std::string& run_dir, double tactile_rate_hz,
                  const std::string& checkpoint = "");
  /// A new episode: clears the tactile history and the filter.
  void reset();
  /// new_samples: [n] + the skin's sample shape; time_s: this control step's time.
  /// Returns the confirmed affordance. Until the tactile history is complete
  /// (complete_history_samples) there is no estimate: the network and the filter do not run,
  /// the state stays no-contact and probabilities() is no-contact.
  int step(const NdArray<float>& new_samples, double time_s);
  /// The raw (unfiltered) probabilities of the last step.
  const std::array<float, kNumAffordances>& probabilities() const { return probabilities_; }
  const AffordanceFilter& filter() const { return filter_; }

 private:
  /// `run`: the run folder's run.json, read once.
  OnlineEstimator(const std::string& run_dir, const Json& run, double tactile_rate_hz,
                  const std::string& checkpoint);

  EstimatorConfig config_;
  EstimatorNet net_;
  TactileGeometry geometry_;
  signals::TactileStream stream_;
  AffordanceFilter filter_;
  signals::TactileStepOutput out_;
  int64_t warmup_samples_ = 0;
  std::array<float, kNumAffordances> probabilities_{};
};

}  // namespace craft
