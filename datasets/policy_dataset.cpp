#include "datasets/policy_dataset.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.h"
#include "core/text.h"
#include "datasets/episode.h"
#include "policy/act_policy.h"

namespace craft::datasets {
namespace {

void demand_width(const std::string& path, const char* object, const NdArray<float>& a,
                  int64_t width, int64_t steps) {
  if (a.rank() != 2 || a.dim(0) != steps || a.dim(1) != width) {
    throw Error(path + ": " + object + ": expected [" + std::to_string(steps) + ", " +
                std::to_string(width) + "] for the model, found " + shape_string(a.shape));
  }
}

}  // namespace

int64_t PolicyDataset::relative_chunk(const PolicyEpisode& ep, int64_t t, float* out) const {
  const int64_t A = model_.action_dim;
  const int64_t valid = std::min(model_.chunk_size, ep.num_steps - t);
  const float* q = ep.qpos.data() + t * model_.qpos_dim;
  for (int64_t j = 0; j < valid; ++j) {
    const float* a = ep.action.data() + (t + j) * A;
    for (int64_t i = 0; i < A; ++i) out[j * A + i] = a[i] - q[i];
  }
  return valid;
}

int64_t PolicyEpisode::bytes() const {
  return static_cast<int64_t>(images.size() + labels.size() +
                              4 * (qpos.size() + qvel.size() + action.size() + sa.size()));
}

PolicyEpisode load_policy_episode(const std::string& path, const models::ActOptions& m,
                                  const signals::TactileTransformConfig& tactile,
                                  bool with_images) {
  EpisodeReadOptions read;
  read.images = with_images && m.num_cameras() > 0;
  read.cameras = m.cameras;
  Episode ep = read_episode(path, read);
  PolicyEpisode out;
  out.path = path;
  const int64_t T = ep.num_steps();
  out.num_steps = T;
  demand_width(path, "/observations/qpos", ep.qpos, m.qpos_dim, T);
  demand_width(path, "/action", ep.action, m.action_dim, T);
  out.qpos = ep.qpos.data;
  out.action = ep.action.data;
  if (m.qvel_dim > 0) {
    demand_width(path, "/observations/qvel", ep.qvel, m.qvel_dim, T);
    out.qvel = ep.qvel.data;
  }
  if (read.images) {
    const int64_t h = m.image_height, w = m.image_width, frame = h * w * 3;
    const int64_t ncam = m.num_cameras();
    out.images.resize(static_cast<size_t>(T * ncam * frame));
    for (int64_t c = 0; c < ncam; ++c) {
      const auto it = ep.images.find(m.cameras[c]);
      if (it == ep.images.end()) {
        throw Error(path + ": /observations/images/" + m.cameras[c] +
                    ": expected the camera (model.cameras), found none");
      }
      const NdArray<uint8_t>& frames = it->second;
      for (int64_t t = 0; t < T; ++t) {
        policy::resize_rgb(frames.row(t), frames.dim(1), frames.dim(2),
                           out.images.data() + (t * ncam + c) * frame, h, w, m.crop_of(c));
      }
    }
  }
  if (m.sa_sensors > 0) {
    if (!ep.has_tactile()) {
      throw Error(path +
                  ": /observations/tactile: expected tactile data (model.sa_sensors > 0), "
                  "found none");
    }
    const signals::TactileEpisodeTransform transform(ep, tactile, path);
    const int64_t images = transform.config().sa_images(transform.geometry());
    if (m.sa_sensors != images || m.sa_channels != 1) {
      throw Error(path + ": model.sa_sensors/sa_channels: expected " + std::to_string(images) +
                  " SA images of 1 channel (the skin is " + transform.geometry().text() +
                  "), found " + std::to_string(m.sa_sensors) + " x " +
                  std::to_string(m.sa_channels));
    }
    signals::TactileStepOutput step;
    const int64_t image = m.sa_height * m.sa_width * m.sa_sensors;
    out.sa.resize(static_cast<size_t>(T * image));
    for (int64_t t = 0; t < T; ++t) {
      transform.step(t, step);
      if (step.sa_images.size() != image) {
        throw Error(path + ": SA images: expected " + std::to_string(m.sa_sensors) + " x " +
                    std::to_string(m.sa_height) + " x " + std::to_string(m.sa_width) +
                    " (model.sa_*), found " + shape_string(step.sa_images.shape) +
                    " (data.tactile.sa_height/sa_width)");
      }
      std::memcpy(out.sa.data() + t * image, step.sa_images.data.data(),
                  static_cast<size_t>(image) * sizeof(float));
    }
  }
  if (m.affordance_token) {
    if (ep.labels.empty()) {
      throw Error(path +
                  ": /labels: expected per-step affordance labels (model."
                  "affordance_token), found none");
    }
    out.labels = ep.labels;
  }
  return out;
}

namespace {

signals::TactileTransformConfig tactile_config(const policy::PolicyDataConfig& data) {
  return parse_fields<signals::TactileTransformConfig>(
      JsonFields(data.tactile, "data.tactile", "config"));
}

/// The skin the files share, or none when they have no tactile data; error for mixed skins.
std::optional<TactileGeometry> dataset_tactile_geometry(const std::vector<std::string>& files) {
  std::vector<std::pair<std::string, TactileGeometry>> geometries;
  for (const auto& file : files) {
    const EpisodeSummary summary = inspect_episode(file);
    if (summary.tactile_geometry) geometries.emplace_back(file, *summary.tactile_geometry);
  }
  if (geometries.empty()) return std::nullopt;
  return require_one_tactile_geometry(std::filesystem::path(files.front()).parent_path().string(),
                                      geometries);
}

}  // namespace

namespace {

/// sa_sensors kFromData: the SA images data.tactile makes of the files' skin.
int64_t data_sa_images(const std::vector<std::string>& files,
                       const policy::PolicyDataConfig& data) {
  const std::optional<TactileGeometry> skin = dataset_tactile_geometry(files);
  if (!skin) {
    throw Error(std::filesystem::path(files.front()).parent_path().string() +
                ": /observations/tactile: expected tactile data (model.sa_sensors -1 counts "
                "the SA images of the data's skin), found none in " +
                std::to_string(files.size()) + " episodes");
  }
  const signals::TactileTransformConfig tactile = tactile_config(data);
  tactile.validate_for(*skin, files.front());
  return tactile.sa_images(*skin);
}

}  // namespace

models::ActOptions resolve_model_from_data(models::ActOptions model,
                                           const std::vector<std::string>& files,
                                           const policy::PolicyDataConfig& data,
                                           const RobotDescription& robot) {
  if (!model.needs_data() || files.empty()) return model;
  if (model.qpos_dim == models::kFromData) model.qpos_dim = robot.joints();
  if (model.qvel_dim == models::kFromData) model.qvel_dim = robot.joints();
  if (model.action_dim == models::kFromData) model.action_dim = robot.action_dim();
  if (model.every_camera()) model.cameras = robot.camera_names();
  if (model.sa_sensors == models::kSaSensorsFromData) {
    model.sa_sensors = data_sa_images(files, data);
  }
  model.validate("the model resolved from " +
                 std::filesystem::path(files.front()).parent_path().string());
  return model;
}

void check_policy_fits_robot(const policy::PolicyRunConfig& config, const RobotDescription& robot,
                             const std::string& dataset) {
  const models::ActOptions& model = config.model;
  const auto refuse = [&](const std::string& field, const std::string& expected,
                          const std::string& found) {
    throw Error(dataset + ": " + field + ": expected " + expected +
                " (the data's robot: " + robot.text() + "), found " + found);
  };
  if (model.qpos_dim != robot.joints()) {
    refuse("model.qpos_dim", std::to_string(robot.joints()) + " joints, or -1 for the data's",
           std::to_string(model.qpos_dim));
  }
  if (model.qvel_dim != 0 && model.qvel_dim != robot.joints()) {
    refuse("model.qvel_dim", "0 or " + std::to_string(robot.joints()) + " (-1: the data's)",
           std::to_string(model.qvel_dim));
  }
  if (model.action_dim != robot.action_dim()) {
    refuse("model.action_dim",
           std::to_string(robot.action_dim()) + " action entries, or -1 for the data's",
           std::to_string(model.action_dim));
  }
  for (const std::string& camera : model.cameras) {
    if (!robot.camera(camera)) {
      refuse("model.cameras", "cameras of the data, or [\"*\"] for all of them",
             "'" + camera + "'" + did_you_mean(camera, robot.camera_names()));
    }
  }
  const policy::PolicyConfig& p = config.policy;
  if ((p.relative_actions() || p.hold_first_query) && robot.action_names != robot.joint_names) {
    refuse(p.relative_actions() ? "policy.action_frame" : "policy.hold_first_query",
           "commands that are the joints in their order (it takes qpos as a command)",
           "commands " + names_text(robot.action_names));
  }
}

PolicyDataset::PolicyDataset(std::vector<std::string> files, const models::ActOptions& model,
                             const policy::PolicyDataConfig& data, bool relative_actions)
    : files_(std::move(files)), model_(model), data_(data), relative_actions_(relative_actions) {
  if (model.needs_data()) {
    throw Error("PolicyDataset: " + join(model.fields_from_data()) +
                ": expected the model resolved from the data (resolve_model_from_data), found "
                "them left to it");
  }
  CRAFT_DEMAND(!relative_actions || model.action_dim == model.qpos_dim,
               "PolicyDataset: relative actions need action_dim == qpos_dim");
  tactile_ = tactile_config(data_);
  starts_.push_back(0);
  std::vector<std::pair<std::string, TactileGeometry>> geometries;
  for (const auto& file : files_) {
    const EpisodeSummary summary = inspect_episode(file);
    if (!summary.valid()) throw EpisodeError(file, summary.problems);
    total_steps_ += summary.num_steps;
    starts_.push_back(total_steps_);
    if (summary.tactile_geometry) geometries.emplace_back(file, *summary.tactile_geometry);
  }
  if (!geometries.empty()) {
    require_one_tactile_geometry(std::filesystem::path(files_.front()).parent_path().string(),
                                 geometries);
  }
}

void PolicyDataset::set_affordance_states(std::vector<std::vector<uint8_t>> states) {
  if (states.size() != files_.size()) {
    throw Error("affordance states: expected one sequence per episode (" +
                std::to_string(files_.size()) + "), found " + std::to_string(states.size()));
  }
  for (size_t e = 0; e < files_.size(); ++e) {
    const int64_t steps = starts_[e + 1] - starts_[e];
    if (static_cast<int64_t>(states[e].size()) != steps) {
      throw Error(files_[e] + ": affordance states: expected " + std::to_string(steps) +
                  " steps as the episode, found " + std::to_string(states[e].size()));
    }
    for (const uint8_t z : states[e]) {
      if (z >= models::kAffordanceClasses) {
        throw Error(files_[e] + ": affordance states: expected classes in [0, " +
                    std::to_string(models::kAffordanceClasses) + "), found " + std::to_string(z));
      }
    }
  }
  affordance_states_ = std::move(states);
}

std::pair<int64_t, int64_t> PolicyDataset::locate(int64_t sample) const {
  CRAFT_DEMAND(sample >= 0 && sample < total_steps_, "PolicyDataset: sample out of range");
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), sample);
  const int64_t e = static_cast<int64_t>(it - starts_.begin()) - 1;
  return {e, sample - starts_[e]};
}

policy::NormStats PolicyDataset::compute_stats() const {
  const models::ActOptions& m = model_;
  policy::StatsAccumulator qpos(m.qpos_dim), qvel(m.qvel_dim), action(m.action_dim);
  std::vector<policy::StatsAccumulator> sa(static_cast<size_t>(m.sa_sensors),
                                           policy::StatsAccumulator(1));
  for (const auto& file : files_) {
    const PolicyEpisode ep = load_policy_episode(file, m, tactile_, /*with_images=*/false);
    qpos.add(ep.qpos.data(), ep.num_steps);
    if (relative_actions_) {
      std::vector<float> chunk(static_cast<size_t>(m.chunk_size * m.action_dim));
      for (int64_t t = 0; t < ep.num_steps; ++t) {
        action.add(chunk.data(), relative_chunk(ep, t, chunk.data()));
      }
    } else {
      action.add(ep.action.data(), ep.num_steps);
    }
    if (m.qvel_dim > 0) qvel.add(ep.qvel.data(), ep.num_steps);
    const int64_t pixels = m.sa_height * m.sa_width;
    for (int64_t t = 0; t < ep.num_steps && m.sa_sensors > 0; ++t) {
      for (int64_t s = 0; s < m.sa_sensors; ++s) {
        sa[s].add(ep.sa.data() + (t * m.sa_sensors + s) * pixels, pixels);
      }
    }
  }
  policy::NormStats stats;
  stats.qpos = qpos.finish("qpos");
  stats.action = action.finish("action");
  if (m.qvel_dim > 0) stats.qvel = qvel.finish("qvel");
  for (int64_t s = 0; s < m.sa_sensors; ++s) {
    const policy::FeatureStats one = sa[s].finish("sa");
    stats.sa.mean.push_back(one.mean[0]);
    stats.sa.std.push_back(one.std[0]);
  }
  return stats;
}

const PolicyEpisode& PolicyDataset::episode(int64_t index) {
  const auto hit = cache_.find(index);
  if (hit != cache_.end()) {
    lru_.remove(index);
    lru_.push_front(index);
    return *hit->second;
  }
  if (uncached_ && uncached_->path == files_[index]) return *uncached_;
  auto ep = std::make_shared<PolicyEpisode>(
      load_policy_episode(files_[index], model_, tactile_, /*with_images=*/true));
  const int64_t limit = data_.cache_mb * 1024 * 1024;
  if (data_.cache_mb > 0 && !warned_cache_full_ &&
      (ep->bytes() > limit || cached_bytes_ + ep->bytes() > limit)) {
    // Random sampling over a cache smaller than the split decodes episodes again and again;
    // training still works, several times slower, so say so once instead of failing.
    warned_cache_full_ = true;
    const double episode_mb = static_cast<double>(ep->bytes()) / (1024.0 * 1024.0);
    std::fprintf(stderr,
                 "craft: warning: this split's share of data.cache_mb (%lld MB) holds fewer than "
                 "its %zu episodes (%s: %.0f MB), so evicted episodes are read and decoded "
                 "again, which slows training. The split needs about %.0f MB: raise "
                 "data.cache_mb.\n",
                 static_cast<long long>(data_.cache_mb), files_.size(), files_[index].c_str(),
                 episode_mb, episode_mb * static_cast<double>(files_.size()));
  }
  if (ep->bytes() > limit) {
    uncached_ = ep;
    return *uncached_;
  }
  while (cached_bytes_ + ep->bytes() > limit && !lru_.empty()) {
    const int64_t victim = lru_.back();
    lru_.pop_back();
    cached_bytes_ -= cache_.at(victim)->bytes();
    cache_.erase(victim);
  }
  cached_bytes_ += ep->bytes();
  lru_.push_front(index);
  return *(cache_[index] = ep);
}

models::ActInputs PolicyDataset::batch(const std::vector<int64_t>& indices,
                                       const policy::NormStats& stats,
                                       const torch::Device& device) {
  const models::ActOptions& m = model_;
  const int64_t B = static_cast<int64_t>(indices.size());
  const int64_t k = m.chunk_size, A = m.action_dim;
  const int64_t ncam = m.num_cameras(), frame = m.image_height * m.image_width * 3;
  const int64_t sa_size = m.sa_sensors * m.sa_height * m.sa_width;
  torch::Tensor images = torch::empty({B, ncam, m.image_height, m.image_width, 3}, torch::kUInt8);
  torch::Tensor qpos = torch::empty({B, m.qpos_dim});
  torch::Tensor qvel = torch::empty({B, m.qvel_dim});
  torch::Tensor sa = torch::empty({B, m.sa_sensors, m.sa_channels, m.sa_height, m.sa_width});
  torch::Tensor z = torch::zeros({B, models::kAffordanceClasses});
  torch::Tensor actions = torch::zeros({B, k, A});  // raw zeros past the end, as ACT
  torch::Tensor is_pad = torch::zeros({B, k}, torch::kBool);
  for (int64_t b = 0; b < B; ++b) {
    const auto [e, t] = locate(indices[b]);
    const PolicyEpisode& ep = episode(e);
    const int64_t T = ep.num_steps;
    if (ncam > 0) {
      std::memcpy(images[b].data_ptr<uint8_t>(), ep.images.data() + t * ncam * frame,
                  static_cast<size_t>(ncam * frame));
    }
    std::memcpy(qpos[b].data_ptr<float>(), ep.qpos.data() + t * m.qpos_dim,
                sizeof(float) * m.qpos_dim);
    if (m.qvel_dim > 0) {
      std::memcpy(qvel[b].data_ptr<float>(), ep.qvel.data() + t * m.qvel_dim,
                  sizeof(float) * m.qvel_dim);
    }
    if (sa_size > 0) {
      std::memcpy(sa[b].data_ptr<float>(), ep.sa.data() + t * sa_size, sizeof(float) * sa_size);
    }
    if (m.affordance_token) {
      z[b][affordance_states_.empty() ? ep.labels[t] : affordance_states_[e][t]] = 1.0f;
    }
    const int64_t valid = std::min(k, T - t);
    if (relative_actions_) {
      relative_chunk(ep, t, actions[b].data_ptr<float>());
    } else {
      std::memcpy(actions[b].data_ptr<float>(), ep.action.data() + t * A,
                  sizeof(float) * valid * A);
    }
    is_pad[b].slice(0, valid).fill_(true);
  }
  auto vec = [&](const std::vector<double>& v) {
    return torch::tensor(v, torch::kFloat64).to(torch::kFloat32);
  };
  models::ActInputs in;
  if (ncam > 0) {
    in.images = policy::preprocess_images(images, m.image_height, m.image_width).to(device);
  }
  in.qpos = ((qpos - vec(stats.qpos.mean)) / vec(stats.qpos.std)).to(device);
  if (m.qvel_dim > 0) in.qvel = ((qvel - vec(stats.qvel.mean)) / vec(stats.qvel.std)).to(device);
  if (sa_size > 0) {
    in.sa = ((sa - vec(stats.sa.mean).view({1, -1, 1, 1, 1})) /
             vec(stats.sa.std).view({1, -1, 1, 1, 1}))
                .to(device);
  }
  if (m.affordance_token) in.affordance = z.to(device);
  in.actions = ((actions - vec(stats.action.mean)) / vec(stats.action.std)).to(device);
  in.is_pad = is_pad.to(device);
  return in;
}

}  // namespace craft::datasets
