#include "models/input_normalization.h"

#include <torch/torch.h>

namespace craft::models {

void InputNormalizedModule::register_input_normalization(torch::IntArrayRef shape,
                                                         std::string who) {
  input_mean_ = register_buffer("input_mean", torch::zeros(shape));
  input_std_ = register_buffer("input_std", torch::ones(shape));
  who_ = std::move(who);
}

void InputNormalizedModule::set_input_normalization(const torch::Tensor& mean,
                                                    const torch::Tensor& std) {
  TORCH_CHECK(mean.sizes() == input_mean_.sizes() && std.sizes() == input_std_.sizes(), who_,
              ": normalisation must be ", input_mean_.sizes(), ", got ", mean.sizes(), " and ",
              std.sizes());
  torch::NoGradGuard no_grad;
  input_mean_.copy_(mean);
  input_std_.copy_(std);
}

torch::Tensor InputNormalizedModule::normalize_input(const torch::Tensor& x) const {
  return (x - input_mean_) / input_std_;
}

}  // namespace craft::models
