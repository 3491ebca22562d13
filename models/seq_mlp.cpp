#include "models/seq_mlp.h"

#include <torch/torch.h>

namespace craft {

SeqMlpImpl::SeqMlpImpl(SeqMlpOptions options) : options_(std::move(options)) { reset(); }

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
  input_mean_ = register_buffer("input_mean", torch::zeros({options_.in_channels, 1}));
  input_std_ = register_buffer("input_std", torch::ones({options_.in_channels, 1}));
}

void SeqMlpImpl::set_input_normalization(const torch::Tensor& mean, const torch::Tensor& std) {
  TORCH_CHECK(mean.sizes() == input_mean_.sizes() && std.sizes() == input_std_.sizes(),
              "seq_mlp: normalisation must be ", input_mean_.sizes(), ", got ", mean.sizes(),
              " and ", std.sizes());
  torch::NoGradGuard no_grad;
  input_mean_.copy_(mean);
  input_std_.copy_(std);
}

torch::Tensor SeqMlpImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 3 && x.size(1) == options_.in_channels &&
                  x.size(2) == options_.in_samples,
              "seq_mlp: expected input [B, ", options_.in_channels, ", ", options_.in_samples,
              "], got ", x.sizes());
  return layers_->forward((x - input_mean_) / input_std_);
}

}  // namespace craft
