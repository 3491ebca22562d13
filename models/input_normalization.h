#pragma once
// A module whose input is standardised by its buffers `input_mean` and `input_std`, so that a
// checkpoint carries its own normalisation.

#include <torch/nn/module.h>

#include <string>

namespace craft::models {

class InputNormalizedModule : public torch::nn::Module {
 public:
  /// mean, std: the shape given to register_input_normalization.
  void set_input_normalization(const torch::Tensor& mean, const torch::Tensor& std);

 protected:
  /// Registers mean 0 and std 1 of `shape` (broadcast against one sample); `who` prefixes
  /// errors ("cwt_cnn").
  void register_input_normalization(torch::IntArrayRef shape, std::string who);
  /// (x - mean) / std.
  torch::Tensor normalize_input(const torch::Tensor& x) const;

 private:
  torch::Tensor input_mean_;
  torch::Tensor input_std_;
  std::string who_;
};

}  // namespace craft::models
