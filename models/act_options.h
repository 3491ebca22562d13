#pragma once
// The ACT / CACT network's settings: the "model" section of a policy config ({"type": "act"}).
// Torch-free, so that configs can be read and checked without compiling libtorch headers.
//
// Defaults are ACT's (tonyzhaozh/act, detr/main.py and imitate_episodes.py): chunk 100, d 512,
// ff 3200, 8 heads, 4 encoder layers, 4 CVAE encoder layers, 1 decoder layer (the only one
// ACT's output depends on), latent 32, dropout 0.1, kl_weight 10, frozen-BN ResNet18.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::models {

inline constexpr int64_t kAffordanceClasses = 3;  ///< no-contact, success, failure

/// A region of a camera frame, as fractions of its height and width, cut out before the resize.
/// Fractions rather than pixels, so that the same config fits any recorded frame size.
struct ImageCrop {
  double top = 0.0;
  double left = 0.0;
  double bottom = 1.0;
  double right = 1.0;
  bool operator==(const ImageCrop& o) const {
    return top == o.top && left == o.left && bottom == o.bottom && right == o.right;
  }
};

/// "act_mean": ACT's mean over all B*k*A elements with padded ones zeroed;
/// "valid_mean": mean over the valid (unpadded) elements only (LeRobot >= 0.6).
enum class LossReduction { kActMean, kValidMean };
constexpr std::array<EnumName<LossReduction>, 2> enum_names(LossReduction) {
  return {{{LossReduction::kActMean, "act_mean"}, {LossReduction::kValidMean, "valid_mean"}}};
}

/// model.qpos_dim, qvel_dim, action_dim and sa_sensors: the data's, counted when the run starts
/// (craft train resolves them from the episodes; the run's config.json records the counts).
inline constexpr int64_t kFromData = -1;
inline constexpr int64_t kSaSensorsFromData = kFromData;
/// model.cameras ["*"]: every camera of the data, in name order.
inline constexpr const char* kEveryCamera = "*";

struct ActOptions {
  // Inputs. ACT: RGB cameras and qpos. CACT(SA): + SA images and qvel. CACT(SA+RA): + z.
  // The robot's sizes and names default to the data's (kFromData, kEveryCamera): a config
  // fits any robot until it names cameras (crops) or fixes a count.
  /// Camera names, in token order; ["*"]: every camera of the data, in name order.
  std::vector<std::string> cameras{kEveryCamera};
  int64_t image_height = 480;  ///< network input size, px (images are resized)
  int64_t image_width = 640;
  /// Per camera name: the region resized to the network input; cameras not named use the whole
  /// frame. A wrist camera cropped around the tool tip sees it at a higher resolution for the
  /// same cost (docs/policy.md, "Image crops").
  std::map<std::string, ImageCrop> image_crops;
  /// Joint angles in the proprio token (and the CVAE encoder); kFromData: the data's joints.
  int64_t qpos_dim = kFromData;
  /// Joint velocities appended to the proprio token; 0 = none (ACT); kFromData: the data's.
  int64_t qvel_dim = 0;
  int64_t action_dim = kFromData;  ///< joint targets per chunk step; kFromData: the data's
  /// SA pressure images (one per tactile sensor, or one pooled); 0 = none (ACT);
  /// kSaSensorsFromData = as many as data.tactile makes of the training data's skin (craft
  /// train resolves it, and the run's config.json records the count).
  int64_t sa_sensors = 0;
  int64_t sa_channels = 1;  ///< channels of one SA image
  int64_t sa_height = 32;   ///< SA image size, px (signals/tactile.h default)
  int64_t sa_width = 32;
  bool affordance_token = false;  ///< the task affordance z [3] as one more token

  // Architecture.
  int64_t chunk_size = 100;  ///< k: actions predicted per query
  int64_t d_model = 512;
  int64_t dim_feedforward = 3200;
  int64_t nheads = 8;
  int64_t enc_layers = 4;      ///< main transformer encoder
  int64_t vae_enc_layers = 4;  ///< CVAE encoder (ACT shares enc_layers)
  int64_t dec_layers = 1;      ///< decoder layers, all used, then a LayerNorm
  int64_t latent_dim = 32;
  double dropout = 0.1;
  bool use_vae = true;    ///< false: no CVAE encoder, latent = 0 always (LeRobot's use_vae)
  bool frozen_bn = true;  ///< FrozenBatchNorm2d in the ResNet18s, as ACT
  /// torchvision ImageNet ResNet18 weights for the camera backbone (docs/policy.md); "" =
  /// random init.
  std::string backbone_weights;

  // Loss and optimisation.
  double kl_weight = 10.0;
  LossReduction loss_reduction = LossReduction::kActMean;
  double lr_backbone = 1e-5;  ///< AdamW lr of the ResNet18 parameters (ACT's lr_backbone)

  int64_t num_cameras() const { return static_cast<int64_t>(cameras.size()); }
  /// The crop of cameras[camera]; the whole frame when it has none.
  ImageCrop crop_of(int64_t camera) const;
  /// Size of the proprio token's input: qpos_dim + qvel_dim.
  int64_t proprio_dim() const { return qpos_dim + qvel_dim; }
  /// 1-D tokens before the image tokens: latent, proprio and (optionally) affordance.
  int64_t num_1d_tokens() const { return affordance_token ? 3 : 2; }

  /// Every key of the "model" object but "type" (act_options_from_json checks it).
  template <class V>
  void fields(V& v) {
    v("cameras", cameras);
    v("image_height", image_height);
    v("image_width", image_width);
    v("image_crops", image_crops);
    v("qpos_dim", qpos_dim);
    v("qvel_dim", qvel_dim);
    v("action_dim", action_dim);
    v("sa_sensors", sa_sensors);
    v("sa_channels", sa_channels);
    v("sa_height", sa_height);
    v("sa_width", sa_width);
    v("affordance_token", affordance_token);
    v("chunk_size", chunk_size);
    v("d_model", d_model);
    v("dim_feedforward", dim_feedforward);
    v("nheads", nheads);
    v("enc_layers", enc_layers);
    v("vae_enc_layers", vae_enc_layers);
    v("dec_layers", dec_layers);
    v("latent_dim", latent_dim);
    v("dropout", dropout);
    v("use_vae", use_vae);
    v("frozen_bn", frozen_bn);
    v("backbone_weights", backbone_weights);
    v("kl_weight", kl_weight);
    v("loss_reduction", loss_reduction);
    v("lr_backbone", lr_backbone);
  }

  /// Error naming the field, the constraint and the value.
  void validate(const std::string& source = "") const;
  /// Whether a count or the cameras are still left to the data (kFromData, kEveryCamera).
  bool needs_data() const;
  /// The fields still left to the data ("model.qpos_dim", "model.cameras", ...).
  std::vector<std::string> fields_from_data() const;
  /// cameras is ["*"].
  bool every_camera() const { return cameras.size() == 1 && cameras[0] == kEveryCamera; }
};

/// Reads the "model" object; "type" must be "act".
ActOptions act_options_from_json(JsonFields fields);
Json to_json(const ActOptions& options);
/// [top, left, bottom, right], as in model.image_crops.
Json to_json(const ImageCrop& crop);
/// ActOptions as a field ("model"): checks "type" as act_options_from_json does; validate()
/// is the caller's.
void read_value(JsonFields& fields, const char* key, ActOptions& out);
Json write_value(const ActOptions& options);
/// model.image_crops as a field: {camera: [top, left, bottom, right]}.
void read_value(JsonFields& fields, const char* key, std::map<std::string, ImageCrop>& out);
Json write_value(const std::map<std::string, ImageCrop>& crops);

}  // namespace craft::models
