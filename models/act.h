#pragma once
// ACT (Zhao et al. 2023; tonyzhaozh/act detr/models/detr_vae.py) and its CACT variants: a CVAE
// whose encoder summarises [CLS, qpos, action chunk] into a latent, and whose decoder is a
// DETR transformer over [latent, proprio, (affordance z), camera tokens, SA tokens] that
// predicts a chunk of actions from learned queries. The shared ACT reference notes
// (shared/notes/ACT_REFERENCE.md) are the spec. Here z is only the task affordance.
//
// Tensors use ACT's sequence-first layout inside the transformer: [S, B, d].
// Module names follow ACT's state dict (backbone = ACT's backbones.0.0.body).

#include <torch/nn/module.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/dropout.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/normalization.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/act_options.h"
#include "models/resnet18.h"

namespace craft::models {

/// ACT's CVAE position table: [1, n, d], angle pos / 10000^(2*(j//2)/d), sin on even j,
/// cos on odd j, positions from 0.
torch::Tensor sinusoid_table(int64_t n_position, int64_t d);

/// DETR's PositionEmbeddingSine(d/2, 10000, normalize=True, scale=2*pi) of an h x w feature
/// map: [1, d, h, w], y channels first, then x.
torch::Tensor sine_position_2d(int64_t height, int64_t width, int64_t d,
                               const torch::Device& device = torch::kCPU);

/// The sizes of one DETR transformer layer (from ActOptions).
struct ActLayerOptions {
  int64_t d_model = 0;
  int64_t nheads = 0;
  int64_t dim_feedforward = 0;
  double dropout = 0.0;
};

/// What DETR's encoder and decoder layers share: the feed-forward block and the first two
/// post-norms with their dropouts, under DETR's parameter names.
class ActLayerBaseImpl : public torch::nn::Module {
 public:
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Dropout dropout{nullptr}, dropout1{nullptr}, dropout2{nullptr};

 protected:
  /// Called after the attention modules are registered, so that the parameters keep DETR's
  /// order (the seeded initialisation follows it).
  void register_feed_forward(const ActLayerOptions& options);
  /// x: [S, B, d] -> [S, B, d], before the residual and the last norm.
  torch::Tensor feed_forward(const torch::Tensor& x);
};

/// DETR post-norm encoder layer; `pos` is added to queries and keys, never to values.
class ActEncoderLayerImpl : public ActLayerBaseImpl {
 public:
  explicit ActEncoderLayerImpl(const ActLayerOptions& options);
  /// src, pos: [S, B, d]; key_padding_mask: [B, S] bool (true = ignore) or undefined.
  torch::Tensor forward(const torch::Tensor& src, const torch::Tensor& pos,
                        const torch::Tensor& key_padding_mask = {});

  torch::nn::MultiheadAttention self_attn{nullptr};
};
TORCH_MODULE(ActEncoderLayer);

/// DETR post-norm decoder layer: self-attention over the queries, cross-attention to memory.
class ActDecoderLayerImpl : public ActLayerBaseImpl {
 public:
  explicit ActDecoderLayerImpl(const ActLayerOptions& options);
  /// tgt, query_pos: [k, B, d]; memory, pos: [S, B, d] -> [k, B, d].
  torch::Tensor forward(const torch::Tensor& tgt, const torch::Tensor& memory,
                        const torch::Tensor& pos, const torch::Tensor& query_pos);

  torch::nn::MultiheadAttention self_attn{nullptr}, multihead_attn{nullptr};
  torch::nn::LayerNorm norm3{nullptr};
  torch::nn::Dropout dropout3{nullptr};
};
TORCH_MODULE(ActDecoderLayer);

/// A stack of encoder layers without a final norm (post-norm DETR).
class ActEncoderImpl : public torch::nn::Module {
 public:
  ActEncoderImpl(int64_t num_layers, const ActLayerOptions& layer);
  torch::Tensor forward(const torch::Tensor& src, const torch::Tensor& pos,
                        const torch::Tensor& key_padding_mask = {});
  torch::nn::ModuleList layers{nullptr};
};
TORCH_MODULE(ActEncoder);

/// A stack of decoder layers followed by a LayerNorm.
class ActDecoderImpl : public torch::nn::Module {
 public:
  ActDecoderImpl(int64_t num_layers, const ActLayerOptions& layer);
  torch::Tensor forward(const torch::Tensor& tgt, const torch::Tensor& memory,
                        const torch::Tensor& pos, const torch::Tensor& query_pos);
  torch::nn::ModuleList layers{nullptr};
  torch::nn::LayerNorm norm{nullptr};
};
TORCH_MODULE(ActDecoder);

/// DETR's Transformer: encoder over the input tokens, decoder from zero targets.
class ActTransformerImpl : public torch::nn::Module {
 public:
  explicit ActTransformerImpl(const ActOptions& options);
  /// src, pos: [S, B, d]; query_pos: [k, B, d] -> decoder output [B, k, d].
  torch::Tensor forward(const torch::Tensor& src, const torch::Tensor& pos,
                        const torch::Tensor& query_pos);
  ActEncoder encoder{nullptr};
  ActDecoder decoder{nullptr};
};
TORCH_MODULE(ActTransformer);

/// One (normalised) batch. Inputs the options do not ask for are left undefined.
struct ActInputs {
  torch::Tensor images;      ///< [B, num_cameras, 3, H, W] float, ImageNet-normalised
  torch::Tensor qpos;        ///< [B, qpos_dim] float, normalised
  torch::Tensor qvel;        ///< [B, qvel_dim] float, normalised (qvel_dim > 0)
  torch::Tensor sa;          ///< [B, sa_sensors, sa_channels, Hs, Ws] float, normalised
  torch::Tensor affordance;  ///< [B, 3] float: z probabilities or one-hot
  /// [B, k, action_dim] normalised targets: when given (training and validation, as ACT),
  /// the CVAE encoder's posterior gives the latent; otherwise the latent is 0.
  torch::Tensor actions;
  torch::Tensor is_pad;  ///< [B, k] bool, true for chunk steps past the episode end
};

struct ActOutputs {
  torch::Tensor actions;     ///< [B, k, action_dim] normalised
  torch::Tensor is_pad_hat;  ///< [B, k, 1] ACT's (untrained) padding logits
  torch::Tensor mu;          ///< [B, latent_dim]; undefined without a posterior
  torch::Tensor logvar;      ///< [B, latent_dim]; undefined without a posterior
};

struct ActLoss {
  torch::Tensor loss;  ///< l1 + kl_weight * kl
  torch::Tensor l1;
  torch::Tensor kl;  ///< summed over latent dims, mean over the batch; 0 without a posterior
};

class ActImpl : public torch::nn::Module {
 public:
  explicit ActImpl(const ActOptions& options = {});
  void reset();
  ActOutputs forward(const ActInputs& inputs);
  /// ACT's loss against inputs.actions / inputs.is_pad, reduced as options.loss_reduction.
  ActLoss loss(const ActOutputs& outputs, const ActInputs& inputs) const;
  /// ResNet18 parameters (ACT's lr_backbone group) and all others.
  std::vector<torch::Tensor> backbone_parameters() const;
  std::vector<torch::Tensor> non_backbone_parameters() const;
  void pretty_print(std::ostream& stream) const override;

  ActOptions options;

  ResNet18 backbone{nullptr};  ///< shared by every camera, as ACT
  torch::nn::Conv2d input_proj{nullptr};
  ResNet18 sa_backbone{nullptr};  ///< shared by the SA sensors, separate from the cameras'
  torch::nn::Conv2d sa_input_proj{nullptr};
  torch::nn::Linear input_proj_robot_state{nullptr};
  torch::nn::Linear affordance_proj{nullptr};
  ActTransformer transformer{nullptr};
  torch::nn::Embedding query_embed{nullptr};
  torch::nn::Linear action_head{nullptr}, is_pad_head{nullptr};
  torch::nn::Embedding additional_pos_embed{nullptr};
  torch::nn::Linear latent_out_proj{nullptr};
  // CVAE encoder.
  ActEncoder encoder{nullptr};
  torch::nn::Embedding cls_embed{nullptr};
  torch::nn::Linear encoder_action_proj{nullptr}, encoder_joint_proj{nullptr};
  torch::nn::Linear latent_proj{nullptr};
  torch::Tensor pos_table;  ///< buffer [1, k + 2, d]

 private:
  torch::Tensor image_tokens(const torch::Tensor& images, ResNet18& net, torch::nn::Conv2d& proj,
                             torch::Tensor& pos) const;
};
TORCH_MODULE(Act);

}  // namespace craft::models
