#include "models/act_options.h"

#include <algorithm>

namespace craft::models {
namespace {

void demand_positive(const std::string& source, const char* field, int64_t value) {
  if (value <= 0) {
    config_value_error(source, std::string("model.") + field, "> 0", std::to_string(value));
  }
}

std::map<std::string, ImageCrop> crops_from_json(const Json& raw, const std::string& source,
                                                 const std::string& path) {
  std::map<std::string, ImageCrop> crops;
  if (raw.is_null()) return crops;
  if (!raw.is_object()) {
    config_value_error(source, path, "an object {camera: [top, left, bottom, right]}", raw.dump());
  }
  for (const auto& [camera, box] : raw.items()) {
    if (!box.is_array() || box.size() != 4 ||
        !std::all_of(box.begin(), box.end(), [](const Json& v) { return v.is_number(); })) {
      config_value_error(source, path + "." + camera, "[top, left, bottom, right] fractions",
                         box.dump());
    }
    crops[camera] = {box[0].get<double>(), box[1].get<double>(), box[2].get<double>(),
                     box[3].get<double>()};
  }
  return crops;
}

}  // namespace

ImageCrop ActOptions::crop_of(int64_t camera) const {
  const auto it = image_crops.find(cameras.at(static_cast<size_t>(camera)));
  return it == image_crops.end() ? ImageCrop{} : it->second;
}

std::vector<std::string> ActOptions::fields_from_data() const {
  std::vector<std::string> fields;
  for (const auto& [name, value] : {std::pair<const char*, int64_t>{"qpos_dim", qpos_dim},
                                    {"qvel_dim", qvel_dim},
                                    {"action_dim", action_dim},
                                    {"sa_sensors", sa_sensors}}) {
    if (value == kFromData) fields.push_back(std::string("model.") + name);
  }
  if (every_camera()) fields.push_back("model.cameras");
  return fields;
}

bool ActOptions::needs_data() const {
  return !fields_from_data().empty();
}

void ActOptions::validate(const std::string& source) const {
  demand_positive(source, "image_height", image_height);
  demand_positive(source, "image_width", image_width);
  if (qpos_dim != kFromData) demand_positive(source, "qpos_dim", qpos_dim);
  if (action_dim != kFromData) demand_positive(source, "action_dim", action_dim);
  demand_positive(source, "chunk_size", chunk_size);
  demand_positive(source, "d_model", d_model);
  demand_positive(source, "dim_feedforward", dim_feedforward);
  demand_positive(source, "nheads", nheads);
  demand_positive(source, "enc_layers", enc_layers);
  demand_positive(source, "dec_layers", dec_layers);
  demand_positive(source, "latent_dim", latent_dim);
  if (qvel_dim < 0 && qvel_dim != kFromData) {
    config_value_error(source, "model.qvel_dim", ">= 0, or -1 for the data's joints",
                       std::to_string(qvel_dim));
  }
  if (sa_sensors < 0 && sa_sensors != kSaSensorsFromData) {
    config_value_error(source, "model.sa_sensors",
                       ">= 0, or -1 for one per SA image of the data's skin",
                       std::to_string(sa_sensors));
  }
  if (sa_sensors != 0) {
    demand_positive(source, "sa_channels", sa_channels);
    demand_positive(source, "sa_height", sa_height);
    demand_positive(source, "sa_width", sa_width);
  }
  if (use_vae) demand_positive(source, "vae_enc_layers", vae_enc_layers);
  // The 2-D sine embedding gives d/2 channels to y and d/2 to x, each interleaving sin/cos.
  if (d_model % 4 != 0) {
    config_value_error(source, "model.d_model", "a multiple of 4", std::to_string(d_model));
  }
  if (d_model % nheads != 0) {
    config_value_error(source, "model.nheads",
                       "a divisor of d_model (" + std::to_string(d_model) + ")",
                       std::to_string(nheads));
  }
  if (!(dropout >= 0.0 && dropout < 1.0)) {
    config_value_error(source, "model.dropout", "in [0, 1)", std::to_string(dropout));
  }
  if (!(kl_weight >= 0.0)) {
    config_value_error(source, "model.kl_weight", ">= 0", std::to_string(kl_weight));
  }
  if (!(lr_backbone >= 0.0)) {
    config_value_error(source, "model.lr_backbone", ">= 0", std::to_string(lr_backbone));
  }
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i] == kEveryCamera && cameras.size() > 1) {
      config_value_error(source, "model.cameras",
                         "camera names, or [\"*\"] alone for every camera of the data",
                         "\"*\" among " + std::to_string(cameras.size()) + " entries");
    }
    if (cameras[i].empty()) {
      config_value_error(source, "model.cameras[" + std::to_string(i) + "]", "a camera name",
                         "\"\"");
    }
    for (size_t j = 0; j < i; ++j) {
      if (cameras[i] == cameras[j]) {
        config_value_error(source, "model.cameras", "distinct names",
                           "\"" + cameras[i] + "\" twice");
      }
    }
  }
  if (cameras.empty() && sa_sensors == 0) {
    config_value_error(source, "model.cameras", "at least one camera or model.sa_sensors != 0",
                       "no image input");
  }
  for (const auto& [camera, c] : image_crops) {
    const std::string path = "model.image_crops." + camera;
    // With every camera of the data, a crop's camera is checked once they are known.
    if (!every_camera() && std::find(cameras.begin(), cameras.end(), camera) == cameras.end()) {
      config_value_error(source, path, "a camera of model.cameras", "\"" + camera + "\"");
    }
    if (!(0.0 <= c.top && c.top < c.bottom && c.bottom <= 1.0 && 0.0 <= c.left &&
          c.left < c.right && c.right <= 1.0)) {
      config_value_error(source, path,
                         "0 <= top < bottom <= 1 and 0 <= left < right <= 1 (frame fractions)",
                         to_json(c).dump());
    }
  }
  if (!backbone_weights.empty() && cameras.empty()) {
    config_value_error(source, "model.backbone_weights", "\"\" when there are no cameras",
                       "\"" + backbone_weights + "\"");
  }
}

namespace {

// "type" names the model family; there is only ACT, so it is checked and not stored.
void check_type(JsonFields& f) {
  std::string type = "act";
  f.get("type", type);
  if (type != "act") config_value_error(f.source(), f.path_of("type"), "\"act\"", type);
}

}  // namespace

ActOptions act_options_from_json(JsonFields f) {
  check_type(f);
  return parse_fields<ActOptions>(std::move(f));
}

void read_value(JsonFields& fields, const char* key, ActOptions& out) {
  JsonFields model = fields.object(key);
  check_type(model);
  read_fields(model, out);
  model.finish();
}

Json write_value(const ActOptions& options) {
  return to_json(options);
}

void read_value(JsonFields& fields, const char* key, std::map<std::string, ImageCrop>& out) {
  out = crops_from_json(fields.raw(key), fields.source(), fields.path_of(key));
}

Json to_json(const ImageCrop& c) {
  return Json::array({c.top, c.left, c.bottom, c.right});
}

Json write_value(const std::map<std::string, ImageCrop>& crops) {
  Json json = Json::object();
  for (const auto& [camera, c] : crops) json[camera] = to_json(c);
  return json;
}

Json to_json(const ActOptions& o) {
  Json json = write_fields(o);
  json["type"] = "act";
  return json;
}

}  // namespace craft::models
