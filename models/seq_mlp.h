#pragma once
// seq-MLP baseline (paper Sec. 4.1): an MLP over the band-passed RA1/RA2 time series of both
// tactile sensors over the same history the CNN sees, giving 3-class logits.

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "models/input_normalization.h"

namespace craft::models {

struct SeqMlpOptions {
  int64_t in_channels = 4;    ///< sensors x bands (2 x 2)
  int64_t in_samples = 1024;  ///< samples per channel
  int64_t num_classes = 3;
  std::vector<int64_t> hidden = {512, 128};
  double dropout = 0.2;
};

/// Input [B, C, T] (C = in_channels, T = in_samples); output logits [B, num_classes].
/// Each channel is standardised with buffers [C, 1] before flattening.
class SeqMlpImpl : public InputNormalizedModule {
 public:
  explicit SeqMlpImpl(SeqMlpOptions options = {});
  void reset();
  torch::Tensor forward(const torch::Tensor& x);
  const SeqMlpOptions& options() const { return options_; }

 private:
  SeqMlpOptions options_;
  torch::nn::Sequential layers_{nullptr};
};
TORCH_MODULE(SeqMlp);

}  // namespace craft::models
