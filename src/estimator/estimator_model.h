#pragma once
// The estimator network behind one interface (cwt_cnn or seq_mlp, chosen by the config).

#include <torch/nn/module.h>
#include <torch/types.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "signals/tactile.h"

namespace craft::estimator {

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

}  // namespace craft::estimator
