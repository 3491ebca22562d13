#include "models/resnet18.h"

#include <torch/torch.h>

#include "core/error.h"
#include "models/state_dict.h"

namespace craft::models {
namespace {

namespace nn = torch::nn;

nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(false));
}

nn::AnyModule norm(int64_t channels, bool frozen) {
  if (frozen) return nn::AnyModule(FrozenBatchNorm2d(channels));
  return nn::AnyModule(nn::BatchNorm2d(channels));
}

/// torchvision's BasicBlock: two 3x3 convs, identity or 1x1-conv shortcut, ReLU after the add.
class BasicBlockImpl : public nn::Module {
 public:
  BasicBlockImpl(int64_t in, int64_t out, int64_t stride, bool frozen_bn) {
    conv1 = register_module("conv1", conv(in, out, 3, stride, 1));
    bn1 = nn::AnyModule(norm(out, frozen_bn));
    register_module("bn1", bn1.ptr());
    conv2 = register_module("conv2", conv(out, out, 3, 1, 1));
    bn2 = nn::AnyModule(norm(out, frozen_bn));
    register_module("bn2", bn2.ptr());
    if (stride != 1 || in != out) {
      downsample = nn::Sequential();
      downsample->push_back(conv(in, out, 1, stride, 0));
      downsample->push_back(norm(out, frozen_bn));
      register_module("downsample", downsample);
    }
  }

  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor y = torch::relu(bn1.forward(conv1->forward(x)));
    y = bn2.forward(conv2->forward(y));
    const torch::Tensor identity = downsample ? downsample->forward(x) : x;
    return torch::relu(y + identity);
  }

  nn::Conv2d conv1{nullptr}, conv2{nullptr};
  nn::AnyModule bn1, bn2;
  nn::Sequential downsample{nullptr};
};
TORCH_MODULE(BasicBlock);

nn::Sequential make_layer(int64_t in, int64_t out, int64_t stride, bool frozen_bn) {
  nn::Sequential layer;
  layer->push_back(BasicBlock(in, out, stride, frozen_bn));
  layer->push_back(BasicBlock(out, out, 1, frozen_bn));
  return layer;
}

}  // namespace

FrozenBatchNorm2dImpl::FrozenBatchNorm2dImpl(int64_t num_features, double eps)
    : num_features_(num_features), eps_(eps) {
  weight = register_buffer("weight", torch::ones({num_features}));
  bias = register_buffer("bias", torch::zeros({num_features}));
  running_mean = register_buffer("running_mean", torch::zeros({num_features}));
  running_var = register_buffer("running_var", torch::ones({num_features}));
}

torch::Tensor FrozenBatchNorm2dImpl::forward(const torch::Tensor& x) {
  const torch::Tensor scale = weight * (running_var + eps_).rsqrt();
  const torch::Tensor shift = bias - running_mean * scale;
  return x * scale.reshape({1, -1, 1, 1}) + shift.reshape({1, -1, 1, 1});
}

void FrozenBatchNorm2dImpl::pretty_print(std::ostream& stream) const {
  stream << "craft::models::FrozenBatchNorm2d(" << num_features_ << ", eps=" << eps_ << ")";
}

ResNet18Impl::ResNet18Impl(const ResNet18Options& options_) : options(options_) {
  reset();
}

void ResNet18Impl::reset() {
  TORCH_CHECK(options.in_channels() > 0, "ResNet18: in_channels must be > 0, got ",
              options.in_channels());
  const bool frozen = options.frozen_bn();
  conv1 = register_module("conv1", conv(options.in_channels(), 64, 7, 2, 3));
  bn1 = norm(64, frozen);
  register_module("bn1", bn1.ptr());
  layer1 = register_module("layer1", make_layer(64, 64, 1, frozen));
  layer2 = register_module("layer2", make_layer(64, 128, 2, frozen));
  layer3 = register_module("layer3", make_layer(128, 256, 2, frozen));
  layer4 = register_module("layer4", make_layer(256, kResNet18Channels, 2, frozen));
  // torchvision's init: He-normal (fan_out) convs; BN weight 1, bias 0 (already the defaults).
  for (auto& module : modules(/*include_self=*/false)) {
    if (auto* c = module->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
    }
  }
}

torch::Tensor ResNet18Impl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == options.in_channels(), "ResNet18: expected input [B, ",
              options.in_channels(), ", H, W], got ", x.sizes());
  torch::Tensor y = torch::relu(bn1.forward(conv1->forward(x)));
  y = torch::max_pool2d(y, /*kernel_size=*/3, /*stride=*/2, /*padding=*/1);
  y = layer1->forward(y);
  y = layer2->forward(y);
  y = layer3->forward(y);
  return layer4->forward(y);
}

void ResNet18Impl::pretty_print(std::ostream& stream) const {
  stream << "craft::models::ResNet18(in_channels=" << options.in_channels()
         << ", frozen_bn=" << (options.frozen_bn() ? "true" : "false") << ")";
}

void load_resnet18_weights(ResNet18& net, const std::string& path) {
  const NamedTensors tensors = load_named_tensors(path);
  NamedTensors kept;
  for (const auto& [name, tensor] : tensors) {
    const bool counter =
        name.size() >= 19 && name.compare(name.size() - 19, 19, "num_batches_tracked") == 0;
    if (counter && net->options.frozen_bn()) continue;
    kept[name] = tensor;
  }
  load_module_state(*net, kept, path, {"fc."});
}

}  // namespace craft::models
