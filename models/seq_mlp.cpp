#include "models/seq_mlp.h"

#include <torch/torch.h>

namespace craft::models {

SeqMlpImpl::SeqMlpImpl(SeqMlpOptions options) : options_(std::move(options)) {
  reset();
}

void SeqMlpImpl::reset() {
  TORCH_CHECK(options_.in_channels > 0 && options_.in_samples > 0,
              "seq_mlp: in_channels and in_samples must be > 0, got ", options_.in_channels,
              " and ", options_.in_samples);
  namespace nn = torch::nn;
  layers_ = nn::Sequential(nn::Flatten());
  int64_t in = options_.in_channels * options_.in_samples;
  for (const int64_t width : options_.hidden) {
    TORCH_CHECK(width > 0, "seq_mlp: hidden widths must be > 0, got ", width);
    layers_->push_back(nn::Linear(in, width));
    layers_->push_back(nn::ReLU());
    layers_->push_back(nn::Dropout(options_.dropout));
    in = width;
  }
  layers_->push_back(nn::Linear(in, options_.num_classes));
  register_module("layers", layers_);
  register_input_normalization({options_.in_channels, 1}, "seq_mlp");
}

torch::Tensor SeqMlpImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 3 && x.size(1) == options_.in_channels && x.size(2) == options_.in_samples,
              "seq_mlp: expected input [B, ", options_.in_channels, ", ", options_.in_samples,
              "], got ", x.sizes());
  return layers_->forward(normalize_input(x));
}

}  // namespace craft::models
