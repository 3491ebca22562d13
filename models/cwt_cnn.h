#pragma once
// CWT+CNN task-affordance estimator (paper Sec. 2.4): a small CNN over consecutive RA1/RA2
// scalogram frames of both tactile sensors, stacked along channels, giving 3-class logits.

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "models/input_normalization.h"

namespace craft::models {

struct CwtCnnOptions {
  /// Input channels: sensors x bands x frames (2 x 2 x 4 by default, as the paper stacks four
  /// consecutive scalogram frames of RA1 and RA2 of both sensors).
  int64_t in_channels = 16;
  /// Rows of one scalogram frame (scales); sizes the per-row input normalisation.
  int64_t in_height = 32;
  int64_t num_classes = 3;
  /// Output channels of the conv stages (3x3 conv, batch norm, ReLU, 2x2 max pool each).
  std::vector<int64_t> channels = {32, 64, 128, 128};
  /// Stride of the first conv. 2 (the default) quarters the full-resolution work, where most
  /// multiply-adds were: [16, 32, 16] in -> 16 x 8 -> pooled 8 x 4 before the second stage,
  /// about 2.1 M multiply-adds per step instead of 8.3 M, with the same parameters.
  int64_t stem_stride = 2;
  double dropout = 0.2;
};

/// Input [B, C, H, W] (C = in_channels, H = in_height scales, W >= 1 time columns);
/// output logits [B, num_classes]. The input is standardised per (channel, scale row) with
/// buffers [C, H, 1].
class CwtCnnImpl : public InputNormalizedModule {
 public:
  explicit CwtCnnImpl(CwtCnnOptions options = {});
  void reset();
  torch::Tensor forward(const torch::Tensor& x);
  const CwtCnnOptions& options() const { return options_; }

 private:
  CwtCnnOptions options_;
  torch::nn::Sequential features_{nullptr};
  torch::nn::Sequential head_{nullptr};
};
TORCH_MODULE(CwtCnn);

}  // namespace craft::models
