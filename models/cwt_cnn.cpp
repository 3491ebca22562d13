#include "models/cwt_cnn.h"

#include <torch/torch.h>

namespace craft::models {

CwtCnnImpl::CwtCnnImpl(CwtCnnOptions options) : options_(std::move(options)) {
  reset();
}

void CwtCnnImpl::reset() {
  TORCH_CHECK(options_.in_channels > 0, "cwt_cnn: in_channels must be > 0, got ",
              options_.in_channels);
  TORCH_CHECK(options_.in_height > 0, "cwt_cnn: in_height must be > 0, got ", options_.in_height);
  TORCH_CHECK(!options_.channels.empty(), "cwt_cnn: channels must not be empty");
  TORCH_CHECK(options_.stem_stride >= 1, "cwt_cnn: stem_stride must be >= 1, got ",
              options_.stem_stride);
  namespace nn = torch::nn;
  features_ = nn::Sequential();
  int64_t in = options_.in_channels;
  for (size_t i = 0; i < options_.channels.size(); ++i) {
    const int64_t out = options_.channels[i];
    // No conv bias: the batch norm that follows has its own shift.
    const int64_t stride = i == 0 ? options_.stem_stride : 1;
    features_->push_back(
        nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
    features_->push_back(nn::BatchNorm2d(out));
    features_->push_back(nn::ReLU());
    // Pooling after every stage keeps the per-step cost low (the estimator runs at the
    // control rate); ceil_mode keeps a 1-wide input valid, so few scales or columns still run.
    features_->push_back(nn::MaxPool2d(nn::MaxPool2dOptions(2).ceil_mode(true)));
    in = out;
  }
  head_ = nn::Sequential(nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions({1, 1})), nn::Flatten(),
                         nn::Dropout(options_.dropout), nn::Linear(in, options_.num_classes));
  register_module("features", features_);
  register_module("head", head_);
  register_input_normalization({options_.in_channels, options_.in_height, 1}, "cwt_cnn");
}

torch::Tensor CwtCnnImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == options_.in_channels && x.size(2) == options_.in_height,
              "cwt_cnn: expected input [B, ", options_.in_channels, ", ", options_.in_height,
              ", W], got ", x.sizes());
  return head_->forward(features_->forward(normalize_input(x)));
}

}  // namespace craft::models
