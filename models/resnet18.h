#pragma once
// ResNet18 as in torchvision (BasicBlock, [2, 2, 2, 2]), truncated after layer4 as ACT's
// backbone uses it: no avgpool, no fc; output [B, 512, ceil(H/32), ceil(W/32)].
//
// Parameter and buffer names match torchvision's state dict (conv1, bn1, layer1.0.conv1, ...,
// layer2.0.downsample.0), so ImageNet weights converted from torchvision load by name.

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include <string>

namespace craft::models {

/// torchvision.ops.misc.FrozenBatchNorm2d / ACT's FrozenBatchNorm2d: y = (x - mean) /
/// sqrt(var + eps) * weight + bias, with all four as buffers (never trained, not counted as
/// parameters), eps = 1e-5.
class FrozenBatchNorm2dImpl : public torch::nn::Module {
 public:
  explicit FrozenBatchNorm2dImpl(int64_t num_features, double eps = 1e-5);
  /// [B, C, H, W] -> [B, C, H, W]
  torch::Tensor forward(const torch::Tensor& x);
  void pretty_print(std::ostream& stream) const override;

  torch::Tensor weight, bias, running_mean, running_var;

 private:
  int64_t num_features_;
  double eps_;
};
TORCH_MODULE(FrozenBatchNorm2d);

struct ResNet18Options {
  /// FrozenBatchNorm2d (ACT's default) instead of a trainable BatchNorm2d.
  TORCH_ARG(bool, frozen_bn) = true;
  /// Input channels of conv1: 3 for RGB; SA pressure images use 1. ImageNet weights need 3.
  TORCH_ARG(int64_t, in_channels) = 3;
};

/// Output channels of layer4.
inline constexpr int64_t kResNet18Channels = 512;

class ResNet18Impl : public torch::nn::Module {
 public:
  explicit ResNet18Impl(const ResNet18Options& options = {});
  void reset();
  /// [B, in_channels, H, W] (normalised) -> layer4 features [B, 512, ceil(H/32), ceil(W/32)].
  torch::Tensor forward(const torch::Tensor& x);
  void pretty_print(std::ostream& stream) const override;

  ResNet18Options options;
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::AnyModule bn1;
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
};
TORCH_MODULE(ResNet18);

/// Loads torchvision ImageNet weights saved as a dict of named tensors (docs/policy.md gives
/// the one-line conversion). fc.* and num_batches_tracked are ignored; every other entry of
/// the backbone must be present with the right shape. Error names the file and the key.
void load_resnet18_weights(ResNet18& net, const std::string& path);

}  // namespace craft::models
