#pragma once
// Shared fixtures of the ACT tests: small model options and seeded random inputs.

#include <torch/torch.h>

#include "models/act.h"

namespace craft::test {

/// ACT options with a small transformer: d_model 32, `layers` layers in each of the encoder, the
/// CVAE encoder and the decoder, for a 14-joint robot with one camera "top" (ACT's ALOHA).
inline models::ActOptions small_transformer_options(int64_t dim_feedforward, int64_t nheads,
                                                    int64_t layers, int64_t latent_dim) {
  models::ActOptions o;
  o.cameras = {"top"};
  o.qpos_dim = 14;
  o.action_dim = 14;
  o.d_model = 32;
  o.dim_feedforward = dim_feedforward;
  o.nheads = nheads;
  o.enc_layers = layers;
  o.vae_enc_layers = layers;
  o.dec_layers = layers;
  o.latent_dim = latent_dim;
  return o;
}

/// A small CACT(SA+RA): 2 cameras 64x96, qvel, 2 SA sensors 32x32, affordance, 2 decoder layers.
inline models::ActOptions small_cact_options() {
  models::ActOptions o = small_transformer_options(/*dim_feedforward=*/48, /*nheads=*/4,
                                                   /*layers=*/2, /*latent_dim=*/8);
  o.cameras = {"left", "right"};
  o.image_height = 64;
  o.image_width = 96;
  o.qpos_dim = 5;
  o.qvel_dim = 3;
  o.action_dim = 4;
  o.sa_sensors = 2;
  o.sa_height = 32;
  o.sa_width = 32;
  o.affordance_token = true;
  o.chunk_size = 6;
  return o;
}

/// Plain ACT at a reduced size: one camera, qpos only.
inline models::ActOptions small_act_options() {
  models::ActOptions o = small_transformer_options(/*dim_feedforward=*/64, /*nheads=*/2,
                                                   /*layers=*/1, /*latent_dim=*/4);
  o.cameras = {"top"};
  o.image_height = 64;
  o.image_width = 64;
  o.qpos_dim = 6;
  o.action_dim = 6;
  o.chunk_size = 5;
  return o;
}

/// Random normalised inputs for `o`, with actions and a padding mask (last `pad` steps of the
/// second element padded).
inline models::ActInputs random_inputs(const models::ActOptions& o, int64_t batch, uint64_t seed,
                                       int64_t pad = 2) {
  torch::manual_seed(seed);
  models::ActInputs in;
  in.qpos = torch::randn({batch, o.qpos_dim});
  if (o.qvel_dim > 0) in.qvel = torch::randn({batch, o.qvel_dim});
  if (o.num_cameras() > 0) {
    in.images = torch::randn({batch, o.num_cameras(), 3, o.image_height, o.image_width});
  }
  if (o.sa_sensors > 0) {
    in.sa = torch::randn({batch, o.sa_sensors, o.sa_channels, o.sa_height, o.sa_width});
  }
  if (o.affordance_token) in.affordance = torch::softmax(torch::randn({batch, 3}), 1);
  in.actions = torch::randn({batch, o.chunk_size, o.action_dim});
  in.is_pad = torch::zeros({batch, o.chunk_size}, torch::kBool);
  if (batch > 1 && pad > 0) in.is_pad[1].slice(0, o.chunk_size - pad).fill_(true);
  return in;
}

/// Gives every frozen-BN buffer non-trivial values, so that parity checks exercise them.
inline void randomize_buffers(torch::nn::Module& module, uint64_t seed) {
  torch::manual_seed(seed);
  torch::NoGradGuard no_grad;
  for (auto& item : module.named_buffers()) {
    const std::string& name = item.key();
    torch::Tensor& b = item.value();
    if (name.find("running_var") != std::string::npos) {
      b.uniform_(0.5, 1.5);
    } else if (name.find("pos_table") == std::string::npos) {
      b.copy_(b + 0.1 * torch::randn_like(b));
    }
  }
}

}  // namespace craft::test
