#include "policy/act_policy.h"

#include <torch/torch.h>

#include "core/error.h"
#include "core/worker_thread.h"
#include "models/state_dict.h"

namespace craft::policy {
namespace {

torch::Tensor to_tensor(const std::vector<double>& v) {
  return torch::tensor(v, torch::kFloat64).to(torch::kFloat32);
}

std::vector<double> to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

void check_size(const FeatureStats& stats, int64_t expected, const char* what) {
  if (stats.size() != expected || static_cast<int64_t>(stats.std.size()) != expected) {
    throw Error(std::string("normalisation stats: ") + what + ": expected " +
                std::to_string(expected) + " values, found " + std::to_string(stats.size()));
  }
}

void check_vector(const torch::Tensor& t, int64_t size, const char* what) {
  if (!t.defined() || t.dim() != 1 || t.size(0) != size) {
    throw Error(std::string("policy observation: ") + what + ": expected shape [" +
                std::to_string(size) + "], found " +
                (t.defined() ? c10::str(t.sizes()) : std::string("none")));
  }
}

}  // namespace

TemporalEnsembler::TemporalEnsembler(double coeff, int64_t chunk_size) : chunk_size_(chunk_size) {
  CRAFT_DEMAND(chunk_size > 0, "TemporalEnsembler: chunk_size must be > 0");
  weights_ = torch::exp(-coeff * torch::arange(chunk_size, torch::kFloat64));
  weights_cumsum_ = weights_.cumsum(0);
}

void TemporalEnsembler::reset() {
  ensembled_ = torch::Tensor();
  counts_ = torch::Tensor();
}

torch::Tensor TemporalEnsembler::update(const torch::Tensor& chunk) {
  TORCH_CHECK(chunk.dim() == 3 && chunk.size(1) == chunk_size_,
              "TemporalEnsembler: expected a chunk [B, ", chunk_size_, ", A], got ", chunk.sizes());
  const torch::Tensor c = chunk.detach().to(torch::kCPU, torch::kFloat64);
  if (!ensembled_.defined()) {
    ensembled_ = c.clone();
    counts_ = torch::ones({chunk_size_}, torch::kInt64);
  } else {
    // ensembled_ covers the next k-1 steps; chunk step j is the same time as ensembled_ j.
    const torch::Tensor old_sum = weights_cumsum_.index({counts_ - 1}).view({1, -1, 1});
    const torch::Tensor new_weight = weights_.index({counts_}).view({1, -1, 1});
    const torch::Tensor new_sum = weights_cumsum_.index({counts_}).view({1, -1, 1});
    ensembled_ = (ensembled_ * old_sum + c.slice(1, 0, chunk_size_ - 1) * new_weight) / new_sum;
    counts_ = (counts_ + 1).clamp_max(chunk_size_);
    ensembled_ = torch::cat({ensembled_, c.slice(1, chunk_size_ - 1)}, 1);
    counts_ = torch::cat({counts_, torch::ones({1}, torch::kInt64)});
  }
  const torch::Tensor action = ensembled_.select(1, 0).to(chunk.scalar_type());
  ensembled_ = ensembled_.slice(1, 1);
  counts_ = counts_.slice(0, 1);
  return action;
}

int64_t TemporalEnsembler::ahead(float* out, int64_t max_steps) const {
  if (!ensembled_.defined()) return 0;
  const int64_t n = std::min(max_steps, ensembled_.size(1));
  const int64_t width = ensembled_.size(2);
  const auto steps = ensembled_.accessor<double, 3>();  // a view: nothing is allocated
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t a = 0; a < width; ++a) out[i * width + a] = static_cast<float>(steps[0][i][a]);
  }
  return n;
}

PolicyNormalizerImpl::PolicyNormalizerImpl(const models::ActOptions& o) {
  qpos_mean = register_buffer("qpos_mean", torch::zeros({o.qpos_dim}));
  qpos_std = register_buffer("qpos_std", torch::ones({o.qpos_dim}));
  qvel_mean = register_buffer("qvel_mean", torch::zeros({o.qvel_dim}));
  qvel_std = register_buffer("qvel_std", torch::ones({o.qvel_dim}));
  action_mean = register_buffer("action_mean", torch::zeros({o.action_dim}));
  action_std = register_buffer("action_std", torch::ones({o.action_dim}));
  sa_mean = register_buffer("sa_mean", torch::zeros({o.sa_sensors}));
  sa_std = register_buffer("sa_std", torch::ones({o.sa_sensors}));
}

void PolicyNormalizerImpl::set_stats(const NormStats& s) {
  check_size(s.qpos, qpos_mean.size(0), "qpos");
  check_size(s.action, action_mean.size(0), "action");
  if (qvel_mean.size(0) > 0) check_size(s.qvel, qvel_mean.size(0), "qvel");
  if (sa_mean.size(0) > 0) check_size(s.sa, sa_mean.size(0), "sa");
  torch::NoGradGuard no_grad;
  auto assign = [](torch::Tensor& dst, const std::vector<double>& v) {
    if (dst.size(0) > 0) dst.copy_(to_tensor(v).to(dst.device()));
  };
  assign(qpos_mean, s.qpos.mean);
  assign(qpos_std, s.qpos.std);
  assign(qvel_mean, s.qvel.mean);
  assign(qvel_std, s.qvel.std);
  assign(action_mean, s.action.mean);
  assign(action_std, s.action.std);
  assign(sa_mean, s.sa.mean);
  assign(sa_std, s.sa.std);
}

NormStats PolicyNormalizerImpl::stats() const {
  NormStats s;
  s.qpos = {to_vector(qpos_mean), to_vector(qpos_std)};
  s.qvel = {to_vector(qvel_mean), to_vector(qvel_std)};
  s.action = {to_vector(action_mean), to_vector(action_std)};
  s.sa = {to_vector(sa_mean), to_vector(sa_std)};
  return s;
}

ActPolicyModuleImpl::ActPolicyModuleImpl(const models::ActOptions& options) {
  model = register_module("model", models::Act(options));
  normalizer = register_module("normalizer", PolicyNormalizer(options));
}

torch::Tensor preprocess_images(const torch::Tensor& images_u8, int64_t height, int64_t width,
                                const models::ImageCrop& crop) {
  TORCH_CHECK(
      images_u8.scalar_type() == torch::kUInt8 && images_u8.dim() >= 3 && images_u8.size(-1) == 3,
      "preprocess_images: expected uint8 [..., H, W, 3], got ", images_u8.sizes());
  const torch::Tensor src = images_u8.to(torch::kCPU).contiguous();
  const int64_t h0 = src.size(-3), w0 = src.size(-2);
  const torch::Tensor flat = src.view({-1, h0, w0, 3});
  const int64_t n = flat.size(0);
  torch::Tensor resized = torch::empty({n, height, width, 3}, torch::kUInt8);
  for (int64_t i = 0; i < n; ++i) {
    resize_rgb(flat[i].data_ptr<uint8_t>(), h0, w0, resized[i].data_ptr<uint8_t>(), height, width,
               crop);
  }
  const torch::Tensor mean =
      torch::tensor(std::vector<float>(kImageNetMean.begin(), kImageNetMean.end()))
          .view({1, 3, 1, 1});
  const torch::Tensor std =
      torch::tensor(std::vector<float>(kImageNetStd.begin(), kImageNetStd.end()))
          .view({1, 3, 1, 1});
  const torch::Tensor x = (resized.permute({0, 3, 1, 2}).to(torch::kFloat32) / 255.0 - mean) / std;
  std::vector<int64_t> shape(src.sizes().begin(), src.sizes().end() - 3);
  shape.insert(shape.end(), {3, height, width});
  return x.reshape(shape);
}

torch::Tensor normalize_features(const torch::Tensor& raw, const torch::Tensor& mean,
                                 const torch::Tensor& std) {
  return (raw - mean) / std;
}

ActPolicy::ActPolicy(const models::ActOptions& model, const PolicyConfig& config,
                     const std::string& device)
    : config_(config),
      device_(device),
      module_(model),
      ensembler_(config.temporal_ensemble_coeff, model.chunk_size) {
  config_.validate(model);
  module_->to(device_);
  module_->eval();
  if (config_.prefetch_steps > 0) worker_ = std::make_unique<WorkerThread>();
}

ActPolicy::~ActPolicy() = default;

void ActPolicy::reset() {
  if (worker_) worker_->discard();
  prefetched_ = torch::Tensor();
  hold_pose_ = torch::Tensor();
  hold_steps_left_ = 0;
  ensembler_.reset();
  queue_.clear();
}

models::ActInputs ActPolicy::make_inputs(const PolicyObservation& obs) const {
  const models::ActOptions& o = module_->model->options;
  const PolicyNormalizer& norm = module_->normalizer;
  models::ActInputs in;
  check_vector(obs.qpos, o.qpos_dim, "qpos");
  in.qpos =
      normalize_features(obs.qpos.to(device_, torch::kFloat32), norm->qpos_mean, norm->qpos_std)
          .unsqueeze(0);
  if (o.qvel_dim > 0) {
    check_vector(obs.qvel, o.qvel_dim, "qvel");
    in.qvel =
        normalize_features(obs.qvel.to(device_, torch::kFloat32), norm->qvel_mean, norm->qvel_std)
            .unsqueeze(0);
  }
  if (o.num_cameras() > 0) {
    if (static_cast<int64_t>(obs.images.size()) != o.num_cameras()) {
      throw Error("policy observation: images: expected " + std::to_string(o.num_cameras()) +
                  " cameras, found " + std::to_string(obs.images.size()));
    }
    std::vector<torch::Tensor> cams;
    for (int64_t c = 0; c < o.num_cameras(); ++c) {
      cams.push_back(preprocess_images(obs.images[static_cast<size_t>(c)], o.image_height,
                                       o.image_width, o.crop_of(c)));
    }
    in.images = torch::stack(cams, 0).unsqueeze(0).to(device_);  // [1, N, 3, H, W]
  }
  if (o.sa_sensors > 0) {
    TORCH_CHECK(obs.sa.defined() && obs.sa.dim() == 3 && obs.sa.size(0) == o.sa_sensors &&
                    obs.sa.size(1) == o.sa_height && obs.sa.size(2) == o.sa_width,
                "policy observation: sa: expected [", o.sa_sensors, ", ", o.sa_height, ", ",
                o.sa_width, "]");
    const torch::Tensor sa = obs.sa.to(device_, torch::kFloat32);
    in.sa = ((sa - norm->sa_mean.view({-1, 1, 1})) / norm->sa_std.view({-1, 1, 1}))
                .view({1, o.sa_sensors, o.sa_channels, o.sa_height, o.sa_width});
  }
  if (o.affordance_token) {
    check_vector(obs.affordance, models::kAffordanceClasses, "affordance");
    torch::Tensor z = obs.affordance.to(device_, torch::kFloat32);
    if (config_.affordance_input == AffordanceInput::kOneHot) {
      z = torch::one_hot(z.argmax(), models::kAffordanceClasses).to(torch::kFloat32);
    }
    in.affordance = z.unsqueeze(0);
  }
  return in;
}

torch::Tensor ActPolicy::normalized_chunk(const models::ActInputs& inputs) {
  torch::NoGradGuard no_grad;
  module_->eval();
  return module_->model->forward(inputs).actions;  // latent = 0: no actions given
}

torch::Tensor ActPolicy::absolute_actions(const torch::Tensor& actions,
                                          const torch::Tensor& qpos) const {
  const PolicyNormalizer& norm = module_->normalizer;
  torch::Tensor raw = actions.to(device_) * norm->action_std + norm->action_mean;
  if (config_.relative_actions()) raw = raw + qpos.to(device_, torch::kFloat32);
  return raw.to(torch::kCPU);
}

torch::Tensor ActPolicy::predict_chunk(const PolicyObservation& obs) {
  return absolute_actions(normalized_chunk(make_inputs(obs))[0], obs.qpos);
}

void ActPolicy::start_prefetch(const PolicyObservation& obs) {
  // The worker outlives this call, the caller's buffers do not: it gets its own copies.
  const auto own = [](const torch::Tensor& t) { return t.defined() ? t.clone() : t; };
  models::ActInputs inputs = make_inputs(obs);
  inputs.qpos = own(inputs.qpos);
  inputs.qvel = own(inputs.qvel);
  inputs.images = own(inputs.images);
  inputs.sa = own(inputs.sa);
  inputs.affordance = own(inputs.affordance);
  const torch::Tensor qpos = own(obs.qpos);
  worker_->submit([this, inputs = std::move(inputs), qpos] {
    prefetched_ = absolute_actions(normalized_chunk(inputs)[0], qpos);
  });
}

torch::Tensor ActPolicy::select_action(const PolicyObservation& obs) {
  // Both the ensemble and the queue hold absolute targets: a relative chunk is only meaningful
  // with the qpos of its own query.
  if (config_.temporal_ensemble) {
    return ensembler_.update(predict_chunk(obs).unsqueeze(0))[0];
  }
  const int64_t steps = config_.action_steps(module_->model->options.chunk_size);
  const auto lead = static_cast<size_t>(config_.prefetch_steps);
  if (hold_steps_left_ > 0) {
    --hold_steps_left_;
    return hold_pose_;
  }
  if (queue_.empty()) {
    const bool prefetched = worker_ && worker_->pending();
    if (!prefetched && config_.hold_first_query) {
      start_prefetch(obs);
      hold_pose_ = obs.qpos.to(torch::kCPU, torch::kFloat32).clone();
      hold_steps_left_ = config_.prefetch_steps - 1;
      return hold_pose_;
    }
    // A prefetched chunk was predicted `lead` steps ago: its step `lead` is now, unless the
    // robot held still for those steps. Without the hold, the first query of an episode runs
    // here, inside the step.
    if (prefetched) worker_->wait();
    const torch::Tensor chunk = prefetched ? std::exchange(prefetched_, {}) : predict_chunk(obs);
    const int64_t first = prefetched && !hold_pose_.defined() ? config_.prefetch_steps : 0;
    hold_pose_ = torch::Tensor();
    for (int64_t i = 0; i < steps; ++i) queue_.push_back(chunk[first + i]);
  }
  if (worker_ && queue_.size() == lead && !worker_->pending()) start_prefetch(obs);
  const torch::Tensor action = queue_.front();
  queue_.pop_front();
  return action;
}

int64_t ActPolicy::planned_actions(float* out, int64_t max_steps) const {
  if (config_.temporal_ensemble) return ensembler_.ahead(out, max_steps);
  const int64_t width = module_->model->options.action_dim;
  const int64_t n = std::min<int64_t>(max_steps, static_cast<int64_t>(queue_.size()));
  for (int64_t i = 0; i < n; ++i) {
    std::copy_n(queue_[static_cast<size_t>(i)].data_ptr<float>(), width, out + i * width);
  }
  return n;
}

void ActPolicy::save(const std::string& path) const {
  models::save_named_tensors(path, models::module_state(*module_));
}

void ActPolicy::set_stats(const NormStats& stats) {
  reset();  // no background query may read the statistics while they change
  module_->normalizer->set_stats(stats);
}

void ActPolicy::load(const std::string& path) {
  reset();  // no background query may read the weights while they change
  models::load_module_state(*module_, models::load_named_tensors(path), path);
}

}  // namespace craft::policy
