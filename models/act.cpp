#include "models/act.h"

#include <torch/torch.h>

#include <cmath>

#include "core/error.h"
#include "core/text.h"
#include "models/state_dict.h"

namespace craft::models {
namespace {

namespace nn = torch::nn;

nn::MultiheadAttention attention(const ActLayerOptions& o) {
  return nn::MultiheadAttention(
      nn::MultiheadAttentionOptions(o.d_model, o.nheads).dropout(o.dropout));
}

ActLayerOptions layer_options(const ActOptions& o) {
  return {o.d_model, o.nheads, o.dim_feedforward, o.dropout};
}

nn::LayerNorm layer_norm(int64_t d_model) {
  return nn::LayerNorm(nn::LayerNormOptions({d_model}));
}

/// Attention output only: the weights are never used, and skipping them saves their average.
torch::Tensor attend(nn::MultiheadAttention& mha, const torch::Tensor& q, const torch::Tensor& k,
                     const torch::Tensor& v, const torch::Tensor& key_padding_mask = {}) {
  return std::get<0>(mha->forward(q, k, v, key_padding_mask, /*need_weights=*/false));
}

bool starts_with(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

bool is_backbone_name(const std::string& name) {
  return starts_with(name, "backbone.") || starts_with(name, "sa_backbone.");
}

}  // namespace

torch::Tensor sinusoid_table(int64_t n_position, int64_t d) {
  // Computed in double and rounded once, as ACT's numpy table.
  torch::Tensor table = torch::empty({n_position, d}, torch::kFloat64);
  auto a = table.accessor<double, 2>();
  for (int64_t pos = 0; pos < n_position; ++pos) {
    for (int64_t j = 0; j < d; ++j) {
      const double angle =
          static_cast<double>(pos) / std::pow(10000.0, 2.0 * static_cast<double>(j / 2) / d);
      a[pos][j] = (j % 2 == 0) ? std::sin(angle) : std::cos(angle);
    }
  }
  return table.to(torch::kFloat32).unsqueeze(0);
}

torch::Tensor sine_position_2d(int64_t height, int64_t width, int64_t d,
                               const torch::Device& device) {
  const int64_t num_pos_feats = d / 2;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  const torch::Tensor not_mask = torch::ones({1, height, width}, f32);
  constexpr double kEps = 1e-6;
  const double scale = 2.0 * M_PI;
  torch::Tensor y_embed = not_mask.cumsum(1, torch::kFloat32);
  torch::Tensor x_embed = not_mask.cumsum(2, torch::kFloat32);
  y_embed = y_embed / (y_embed.slice(1, height - 1, height) + kEps) * scale;
  x_embed = x_embed / (x_embed.slice(2, width - 1, width) + kEps) * scale;
  torch::Tensor dim_t = torch::arange(num_pos_feats, f32);
  dim_t = torch::pow(10000.0, 2 * torch::div(dim_t, 2, "floor") / num_pos_feats);
  auto interleave = [&](const torch::Tensor& embed) {
    const torch::Tensor p = embed.unsqueeze(-1) / dim_t;  // [1, H, W, F]
    using torch::indexing::None;
    using torch::indexing::Slice;
    return torch::stack({p.index({"...", Slice(0, None, 2)}).sin(),
                         p.index({"...", Slice(1, None, 2)}).cos()},
                        4)
        .flatten(3);
  };
  return torch::cat({interleave(y_embed), interleave(x_embed)}, 3).permute({0, 3, 1, 2});
}

void ActLayerBaseImpl::register_feed_forward(const ActLayerOptions& o) {
  linear1 = register_module("linear1", nn::Linear(o.d_model, o.dim_feedforward));
  dropout = register_module("dropout", nn::Dropout(o.dropout));
  linear2 = register_module("linear2", nn::Linear(o.dim_feedforward, o.d_model));
  norm1 = register_module("norm1", layer_norm(o.d_model));
  norm2 = register_module("norm2", layer_norm(o.d_model));
  dropout1 = register_module("dropout1", nn::Dropout(o.dropout));
  dropout2 = register_module("dropout2", nn::Dropout(o.dropout));
}

torch::Tensor ActLayerBaseImpl::feed_forward(const torch::Tensor& x) {
  return linear2(dropout(torch::relu(linear1(x))));
}

ActEncoderLayerImpl::ActEncoderLayerImpl(const ActLayerOptions& o) {
  self_attn = register_module("self_attn", attention(o));
  register_feed_forward(o);
}

torch::Tensor ActEncoderLayerImpl::forward(const torch::Tensor& src, const torch::Tensor& pos,
                                           const torch::Tensor& key_padding_mask) {
  const torch::Tensor qk = src + pos;
  torch::Tensor x = norm1(src + dropout1(attend(self_attn, qk, qk, src, key_padding_mask)));
  return norm2(x + dropout2(feed_forward(x)));
}

ActDecoderLayerImpl::ActDecoderLayerImpl(const ActLayerOptions& o) {
  self_attn = register_module("self_attn", attention(o));
  multihead_attn = register_module("multihead_attn", attention(o));
  register_feed_forward(o);
  norm3 = register_module("norm3", layer_norm(o.d_model));
  dropout3 = register_module("dropout3", nn::Dropout(o.dropout));
}

torch::Tensor ActDecoderLayerImpl::forward(const torch::Tensor& tgt, const torch::Tensor& memory,
                                           const torch::Tensor& pos,
                                           const torch::Tensor& query_pos) {
  const torch::Tensor qk = tgt + query_pos;
  torch::Tensor x = norm1(tgt + dropout1(attend(self_attn, qk, qk, tgt)));
  x = norm2(x + dropout2(attend(multihead_attn, x + query_pos, memory + pos, memory)));
  return norm3(x + dropout3(feed_forward(x)));
}

ActEncoderImpl::ActEncoderImpl(int64_t num_layers, const ActLayerOptions& layer) {
  layers = register_module("layers", nn::ModuleList());
  for (int64_t i = 0; i < num_layers; ++i) layers->push_back(ActEncoderLayer(layer));
}

torch::Tensor ActEncoderImpl::forward(const torch::Tensor& src, const torch::Tensor& pos,
                                      const torch::Tensor& key_padding_mask) {
  torch::Tensor x = src;
  for (const auto& layer : *layers) {
    x = layer->as<ActEncoderLayer>()->forward(x, pos, key_padding_mask);
  }
  return x;
}

ActDecoderImpl::ActDecoderImpl(int64_t num_layers, const ActLayerOptions& layer) {
  layers = register_module("layers", nn::ModuleList());
  for (int64_t i = 0; i < num_layers; ++i) layers->push_back(ActDecoderLayer(layer));
  norm = register_module("norm", layer_norm(layer.d_model));
}

torch::Tensor ActDecoderImpl::forward(const torch::Tensor& tgt, const torch::Tensor& memory,
                                      const torch::Tensor& pos, const torch::Tensor& query_pos) {
  torch::Tensor x = tgt;
  for (const auto& layer : *layers) {
    x = layer->as<ActDecoderLayer>()->forward(x, memory, pos, query_pos);
  }
  return norm(x);
}

ActTransformerImpl::ActTransformerImpl(const ActOptions& o) {
  encoder = register_module("encoder", ActEncoder(o.enc_layers, layer_options(o)));
  decoder = register_module("decoder", ActDecoder(o.dec_layers, layer_options(o)));
  // DETR's Transformer._reset_parameters.
  torch::NoGradGuard no_grad;
  for (auto& p : parameters()) {
    if (p.dim() > 1) nn::init::xavier_uniform_(p);
  }
}

torch::Tensor ActTransformerImpl::forward(const torch::Tensor& src, const torch::Tensor& pos,
                                          const torch::Tensor& query_pos) {
  const torch::Tensor memory = encoder(src, pos);
  const torch::Tensor hs = decoder(torch::zeros_like(query_pos), memory, pos, query_pos);
  return hs.transpose(0, 1);
}

ActImpl::ActImpl(const ActOptions& options_) : options(options_) {
  reset();
}

void ActImpl::reset() {
  options.validate();
  if (options.needs_data()) {
    throw Error(join(options.fields_from_data()) +
                ": expected counts and camera names to build the network, found them left to "
                "the data (-1, [\"*\"]): resolve them from the data first (craft train does, "
                "and `craft info --config FILE --data DIR`)");
  }
  const ActOptions& o = options;
  const int64_t d = o.d_model;
  if (o.num_cameras() > 0) {
    backbone = register_module("backbone",
                               ResNet18(ResNet18Options().frozen_bn(o.frozen_bn).in_channels(3)));
    if (!o.backbone_weights.empty()) load_resnet18_weights(backbone, o.backbone_weights);
    input_proj =
        register_module("input_proj", nn::Conv2d(nn::Conv2dOptions(kResNet18Channels, d, 1)));
  }
  if (o.sa_sensors > 0) {
    sa_backbone = register_module(
        "sa_backbone",
        ResNet18(ResNet18Options().frozen_bn(o.frozen_bn).in_channels(o.sa_channels)));
    sa_input_proj =
        register_module("sa_input_proj", nn::Conv2d(nn::Conv2dOptions(kResNet18Channels, d, 1)));
  }
  input_proj_robot_state =
      register_module("input_proj_robot_state", nn::Linear(o.proprio_dim(), d));
  if (o.affordance_token) {
    affordance_proj = register_module("affordance_proj", nn::Linear(kAffordanceClasses, d));
  }
  transformer = register_module("transformer", ActTransformer(o));
  query_embed = register_module("query_embed", nn::Embedding(o.chunk_size, d));
  action_head = register_module("action_head", nn::Linear(d, o.action_dim));
  is_pad_head = register_module("is_pad_head", nn::Linear(d, 1));
  additional_pos_embed =
      register_module("additional_pos_embed", nn::Embedding(o.num_1d_tokens(), d));
  latent_out_proj = register_module("latent_out_proj", nn::Linear(o.latent_dim, d));
  if (o.use_vae) {
    encoder = register_module("encoder", ActEncoder(o.vae_enc_layers, layer_options(o)));
    cls_embed = register_module("cls_embed", nn::Embedding(1, d));
    encoder_action_proj = register_module("encoder_action_proj", nn::Linear(o.action_dim, d));
    encoder_joint_proj = register_module("encoder_joint_proj", nn::Linear(o.qpos_dim, d));
    latent_proj = register_module("latent_proj", nn::Linear(d, 2 * o.latent_dim));
    pos_table = register_buffer("pos_table", sinusoid_table(o.chunk_size + 2, d));
  }
}

torch::Tensor ActImpl::image_tokens(const torch::Tensor& images, ResNet18& net, nn::Conv2d& proj,
                                    torch::Tensor& pos) const {
  // images [B, N, C, H, W] -> tokens [h * N * w, B, d], ACT's camera concatenation along width.
  const int64_t batch = images.size(0);
  const int64_t n = images.size(1);
  torch::Tensor features;  // [B, N, d, h, w]
  if (net->options.frozen_bn() || n == 1) {
    // Frozen BN has no batch statistics, so one backbone call over all images is exact.
    const torch::Tensor f = proj(net(images.flatten(0, 1)));
    features = f.view({batch, n, f.size(1), f.size(2), f.size(3)});
  } else {
    std::vector<torch::Tensor> per_image;
    for (int64_t i = 0; i < n; ++i) per_image.push_back(proj(net(images.select(1, i))));
    features = torch::stack(per_image, 1);
  }
  const int64_t d = features.size(2), h = features.size(3), w = features.size(4);
  const torch::Tensor joined = features.permute({0, 2, 3, 1, 4}).reshape({batch, d, h, n * w});
  pos = sine_position_2d(h, w, d, images.device()).repeat({1, 1, 1, n});
  pos = pos.flatten(2).permute({2, 0, 1}).repeat({1, batch, 1});
  return joined.flatten(2).permute({2, 0, 1});
}

ActOutputs ActImpl::forward(const ActInputs& in) {
  const ActOptions& o = options;
  TORCH_CHECK(in.qpos.defined() && in.qpos.dim() == 2 && in.qpos.size(1) == o.qpos_dim,
              "Act: expected qpos [B, ", o.qpos_dim, "]");
  const int64_t batch = in.qpos.size(0);
  const torch::Device device = in.qpos.device();
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  ActOutputs out;

  torch::Tensor latent;  // [B, latent_dim]: the CVAE sample; z is the affordance
  if (o.use_vae && in.actions.defined()) {
    TORCH_CHECK(in.actions.dim() == 3 && in.actions.size(0) == batch &&
                    in.actions.size(1) == o.chunk_size && in.actions.size(2) == o.action_dim,
                "Act: expected actions [", batch, ", ", o.chunk_size, ", ", o.action_dim, "], got ",
                in.actions.sizes());
    const torch::Tensor action_embed = encoder_action_proj(in.actions);         // [B, k, d]
    const torch::Tensor qpos_embed = encoder_joint_proj(in.qpos).unsqueeze(1);  // [B, 1, d]
    const torch::Tensor cls = cls_embed->weight.unsqueeze(0).repeat({batch, 1, 1});
    const torch::Tensor encoder_input =
        torch::cat({cls, qpos_embed, action_embed}, 1).permute({1, 0, 2});  // [k+2, B, d]
    const torch::Tensor pad_actions =
        in.is_pad.defined() ? in.is_pad.to(torch::kBool)
                            : torch::zeros({batch, o.chunk_size}, f32.dtype(torch::kBool));
    const torch::Tensor mask =
        torch::cat({torch::zeros({batch, 2}, f32.dtype(torch::kBool)), pad_actions}, 1);
    const torch::Tensor cls_out =
        encoder(encoder_input, pos_table.permute({1, 0, 2}), mask).select(0, 0);  // [B, d]
    const torch::Tensor latent_info = latent_proj(cls_out);
    out.mu = latent_info.slice(1, 0, o.latent_dim);
    out.logvar = latent_info.slice(1, o.latent_dim, 2 * o.latent_dim);
    latent = out.mu + (out.logvar / 2).exp() * torch::randn_like(out.mu);
  } else {
    latent = torch::zeros({batch, o.latent_dim}, f32);
  }

  torch::Tensor proprio = in.qpos;
  if (o.qvel_dim > 0) {
    TORCH_CHECK(in.qvel.defined() && in.qvel.dim() == 2 && in.qvel.size(1) == o.qvel_dim,
                "Act: expected qvel [B, ", o.qvel_dim, "]");
    proprio = torch::cat({in.qpos, in.qvel}, 1);
  }
  std::vector<torch::Tensor> tokens{latent_out_proj(latent), input_proj_robot_state(proprio)};
  if (o.affordance_token) {
    TORCH_CHECK(in.affordance.defined() && in.affordance.dim() == 2 &&
                    in.affordance.size(1) == kAffordanceClasses,
                "Act: expected affordance [B, ", kAffordanceClasses, "]");
    tokens.push_back(affordance_proj(in.affordance));
  }
  std::vector<torch::Tensor> src{torch::stack(tokens, 0)};  // [n1, B, d]
  std::vector<torch::Tensor> pos{additional_pos_embed->weight.unsqueeze(1).repeat({1, batch, 1})};
  if (o.num_cameras() > 0) {
    TORCH_CHECK(in.images.defined() && in.images.dim() == 5 && in.images.size(0) == batch &&
                    in.images.size(1) == o.num_cameras() && in.images.size(2) == 3,
                "Act: expected images [", batch, ", ", o.num_cameras(), ", 3, H, W]");
    torch::Tensor image_pos;
    src.push_back(image_tokens(in.images, backbone, input_proj, image_pos));
    pos.push_back(image_pos);
  }
  if (o.sa_sensors > 0) {
    TORCH_CHECK(in.sa.defined() && in.sa.dim() == 5 && in.sa.size(0) == batch &&
                    in.sa.size(1) == o.sa_sensors && in.sa.size(2) == o.sa_channels,
                "Act: expected sa [", batch, ", ", o.sa_sensors, ", ", o.sa_channels, ", H, W]");
    torch::Tensor sa_pos;
    src.push_back(image_tokens(in.sa, sa_backbone, sa_input_proj, sa_pos));
    pos.push_back(sa_pos);
  }
  const torch::Tensor query_pos = query_embed->weight.unsqueeze(1).repeat({1, batch, 1});
  const torch::Tensor hs = transformer(torch::cat(src, 0), torch::cat(pos, 0), query_pos);
  out.actions = action_head(hs);
  out.is_pad_hat = is_pad_head(hs);
  return out;
}

ActLoss ActImpl::loss(const ActOutputs& outputs, const ActInputs& inputs) const {
  TORCH_CHECK(inputs.actions.defined(), "Act::loss: inputs.actions is required");
  const torch::Tensor all_l1 = (inputs.actions - outputs.actions).abs();  // [B, k, A]
  ActLoss loss;
  if (inputs.is_pad.defined()) {
    const torch::Tensor valid = inputs.is_pad.logical_not().unsqueeze(-1).to(all_l1.dtype());
    const torch::Tensor masked = all_l1 * valid;
    if (options.loss_reduction == LossReduction::kActMean) {
      loss.l1 = masked.mean();
    } else {
      loss.l1 = masked.sum() / (valid.sum() * all_l1.size(2)).clamp_min(1.0);
    }
  } else {
    loss.l1 = all_l1.mean();
  }
  if (outputs.mu.defined()) {
    const torch::Tensor& mu = outputs.mu;
    const torch::Tensor& logvar = outputs.logvar;
    loss.kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean(0);
  } else {
    loss.kl = torch::zeros({}, all_l1.options());
  }
  loss.loss = loss.l1 + options.kl_weight * loss.kl;
  return loss;
}

std::vector<torch::Tensor> ActImpl::backbone_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& item : named_parameters()) {
    if (is_backbone_name(item.key())) out.push_back(item.value());
  }
  return out;
}

std::vector<torch::Tensor> ActImpl::non_backbone_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& item : named_parameters()) {
    if (!is_backbone_name(item.key())) out.push_back(item.value());
  }
  return out;
}

void ActImpl::pretty_print(std::ostream& stream) const {
  stream << "craft::models::Act(cameras=" << options.num_cameras()
         << ", sa_sensors=" << options.sa_sensors << ", chunk_size=" << options.chunk_size
         << ", d_model=" << options.d_model << ")";
}

}  // namespace craft::models
