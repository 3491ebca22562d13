#include "train/policy_run.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

#include "core/compute.h"
#include "core/fs.h"
#include "core/text.h"
#include "core/torch_info.h"
#include "datasets/episode.h"
#include "datasets/policy_dataset.h"
#include "distributed/group.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "train/data_checks.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"
#include "train/split.h"
#include "train/train_config.h"
#include "train/trainer.h"

namespace craft::train {
namespace {

constexpr int64_t kValBatch = 16;
constexpr const char* kStatsFile = "stats.json";

std::vector<int64_t> to_indices(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU, torch::kLong).contiguous();
  return std::vector<int64_t>(c.data_ptr<int64_t>(), c.data_ptr<int64_t>() + c.numel());
}

class PolicyTask : public TrainTask {
 public:
  PolicyTask(policy::ActPolicyModule module, datasets::PolicyDataset& train,
             datasets::PolicyDataset& val, policy::NormStats stats, int64_t max_val_samples)
      : module_(std::move(module)), train_(train), val_(val), stats_(std::move(stats)) {
    const int64_t n = val_.num_samples();
    const int64_t count = std::min(n, std::max<int64_t>(1, max_val_samples));
    for (int64_t i = 0; i < count; ++i) val_indices_.push_back(i * n / count);
  }

  torch::nn::Module& module() override { return *module_; }
  int64_t num_train_samples() const override { return train_.num_samples(); }

  // ACT's two learning rates: lr for the transformer and heads, lr_backbone for the ResNet18s.
  std::vector<ParameterGroup> parameter_groups() override {
    return {
        ParameterGroup{module_->model->non_backbone_parameters(), -1.0},
        ParameterGroup{module_->model->backbone_parameters(), module_->model->options.lr_backbone}};
  }

  torch::Tensor train_loss(const torch::Tensor& indices, const torch::Device& device) override {
    const models::ActInputs in = train_.batch(to_indices(indices), stats_, device);
    const models::ActLoss parts = module_->model->loss(module_->model->forward(in), in);
    last_parts_ = {{"l1", parts.l1.item<double>()}, {"kl", parts.kl.item<double>()}};
    return parts.loss;
  }

  std::map<std::string, double> last_loss_parts() const override { return last_parts_; }

  Validation validate(const torch::Device& device) override {
    // As ACT: the posterior z on validation; l1_prior is the z = 0 error that inference sees.
    double loss = 0.0, l1 = 0.0, kl = 0.0, l1_prior = 0.0;
    int64_t seen = 0;
    for (size_t begin = 0; begin < val_indices_.size(); begin += kValBatch) {
      const size_t end = std::min(val_indices_.size(), begin + kValBatch);
      const std::vector<int64_t> idx(val_indices_.begin() + begin, val_indices_.begin() + end);
      const models::ActInputs in = val_.batch(idx, stats_, device);
      const auto parts = module_->model->loss(module_->model->forward(in), in);
      models::ActInputs prior_in = in;
      prior_in.actions = torch::Tensor();
      models::ActOutputs prior = module_->model->forward(prior_in);
      prior.mu = torch::Tensor();
      const double w = static_cast<double>(idx.size());
      loss += w * parts.loss.item<double>();
      l1 += w * parts.l1.item<double>();
      kl += w * parts.kl.item<double>();
      l1_prior += w * module_->model->loss(prior, in).l1.item<double>();
      seen += static_cast<int64_t>(idx.size());
    }
    Validation v;
    const double n = static_cast<double>(std::max<int64_t>(1, seen));
    v.loss = loss / n;
    v.score = -v.loss;  // ACT keeps the lowest validation loss
    v.metrics = {{"l1", l1 / n}, {"kl", kl / n}, {"l1_prior", l1_prior / n}};
    return v;
  }

 private:
  policy::ActPolicyModule module_;
  datasets::PolicyDataset& train_;
  datasets::PolicyDataset& val_;
  policy::NormStats stats_;
  std::vector<int64_t> val_indices_;
  std::map<std::string, double> last_parts_;
};

std::string file_name(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace

namespace {

/// The checkpoint c.init names, "" for fresh weights. Checked before the run folder is made
/// and the data loads (minutes on a large dataset): a probe module takes the checkpoint as the
/// run's module will, so one that does not fit the model is refused before any run file
/// exists. The probe's own random init is thrown away: the run's module is seeded and built
/// later, as without init.
std::string checked_init_checkpoint(const policy::PolicyRunConfig& c) {
  if (c.init.from.empty()) return "";
  const std::string checkpoint =
      is_directory(c.init.from) ? run_file(c.init.from, kRunLastCheckpoint) : c.init.from;
  if (!path_exists(checkpoint)) {
    throw Error("init.from: " + checkpoint + ": expected a checkpoint, found no such file");
  }
  policy::ActPolicyModule probe(c.model);
  if (!c.init.partial) {
    models::load_checkpoint_weights(*probe, checkpoint);
  } else if (const models::PartialLoadReport loaded =
                 models::load_matching_checkpoint_weights(*probe, checkpoint);
             loaded.loaded.empty()) {
    throw Error("init.partial: " + checkpoint +
                ": expected tensors matching the config's model, found none of " +
                std::to_string(loaded.fresh.size()));
  }
  return checkpoint;
}

}  // namespace

namespace {

/// A run's episodes, split and datasets, with the statistics and the z source.
struct PolicyData {
  RunDataRecord record;  ///< the data as run.json records it
  EpisodeSplit split;
  std::unique_ptr<datasets::PolicyDataset> train, val;
  std::optional<PolicyAffordanceRecord> affordance;
  policy::NormStats stats;
  double load_time_s = 0.0;
};

PolicyData load_policy_data(const policy::PolicyRunConfig& c, const std::string& run_dir,
                            const std::string& data_dir, uint64_t seed,
                            const TrainRunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<std::string> files = datasets::list_episode_files(data_dir);
  std::map<std::string, std::string> by_name;
  std::vector<std::string> names, strata;
  std::vector<std::pair<std::string, RobotDescription>> robots;
  PolicyData data;
  for (const auto& file : files) {
    by_name[file_name(file)] = file;
    names.push_back(file_name(file));
    const datasets::EpisodeSummary summary = datasets::inspect_episode(file);
    if (!summary.valid()) throw EpisodeError(file, summary.problems);
    strata.push_back(summary.torque_condition);
    robots.emplace_back(file, summary.robot);
    if (file == files.front()) {
      data.record.control_rate_hz = summary.control_rate_hz;
      data.record.tactile_rate_hz = summary.tactile_rate_hz;
      if (summary.tactile_geometry) data.record.tactile_geometry = *summary.tactile_geometry;
    }
  }
  data.record.data_dir = data_dir;
  data.record.robot = datasets::require_one_robot(data_dir, robots);
  data.record.command_ranges = datasets::dataset_command_ranges(files);
  std::vector<std::string> problems;  // all at once, before the episodes are read
  add_problem_of([&] { datasets::check_policy_fits_robot(c, data.record.robot, data_dir); },
                 problems);
  add_problem_of(
      [&] {
        data.split = run_episode_split(run_dir, options.resume, names, strata, c.data.val_fraction,
                                       seed, data_dir, options.group);
      },
      problems);
  throw_data_problems(data_dir, problems);
  require_same_run(options.group, to_json(c), data_dir, names);
  auto paths = [&](const std::vector<std::string>& list) {
    std::vector<std::string> out;
    for (const auto& name : list) {
      const auto it = by_name.find(name);
      if (it == by_name.end()) {
        throw Error(run_file(run_dir, kRunSplitFile) + ": " + name + ": expected the episode in " +
                    data_dir + ", found none");
      }
      out.push_back(it->second);
    }
    return out;
  };
  // The cache budget is shared: training episodes first, validation gets what a fraction
  // of it needs.
  policy::PolicyDataConfig val_data = c.data;
  val_data.cache_mb = static_cast<int64_t>(c.data.cache_mb * c.data.val_fraction);
  policy::PolicyDataConfig train_data = c.data;
  train_data.cache_mb = c.data.cache_mb - val_data.cache_mb;
  const bool relative = c.policy.relative_actions();
  data.train = std::make_unique<datasets::PolicyDataset>(paths(data.split.train), c.model,
                                                         train_data, relative);
  data.val =
      std::make_unique<datasets::PolicyDataset>(paths(data.split.val), c.model, val_data, relative);
  if (c.data.affordance_from_estimator()) {
    EstimatedAffordance z_train = estimate_affordance_states(
        c.data.estimator, paths(data.split.train), c.data.estimator_online, options.progress);
    EstimatedAffordance z_val = estimate_affordance_states(
        c.data.estimator, paths(data.split.val), c.data.estimator_online, options.progress);
    data.affordance =
        PolicyAffordanceRecord{c.data.estimator, z_train.checkpoint_step, z_train.filter,
                               z_train.label_agreement, z_val.label_agreement};
    data.train->set_affordance_states(std::move(z_train.states));
    data.val->set_affordance_states(std::move(z_val.states));
    if (options.progress) {
      std::fprintf(stderr, "affordance: z from %s (filter %s), %s of steps as labelled\n",
                   c.data.estimator.c_str(), z_train.filter.dump().c_str(),
                   percent_text(z_train.label_agreement).c_str());
    }
  }
  // ACT computes the statistics over every episode, validation included.
  data.stats = datasets::PolicyDataset(files, c.model, c.data, relative).compute_stats();
  data.load_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return data;
}

/// Loads the init checkpoint (checked_init_checkpoint) into the run's module.
PolicyInitRecord load_init_weights(policy::ActPolicyModule& module, const std::string& checkpoint,
                                   bool partial, bool progress) {
  PolicyInitRecord init;
  init.checkpoint = checkpoint;
  init.partial = partial;
  if (!partial) {
    init.step = models::load_checkpoint_weights(*module, checkpoint);
    return init;
  }
  const models::PartialLoadReport loaded =
      models::load_matching_checkpoint_weights(*module, checkpoint);
  init.step = loaded.step;
  init.loaded = static_cast<int64_t>(loaded.loaded.size());
  init.grown = loaded.grown;
  init.fresh = loaded.fresh;
  init.unused = loaded.unused;
  if (progress) {
    std::fprintf(stderr,
                 "init: %zu tensors from %s, %zu grown (leading rows copied), %zu fresh, "
                 "%zu of its unused\n",
                 loaded.loaded.size(), checkpoint.c_str(), loaded.grown.size(), loaded.fresh.size(),
                 loaded.unused.size());
  }
  return init;
}

}  // namespace

Json to_json(const PolicyInitRecord& init) {
  Json j = {{"checkpoint", init.checkpoint}, {"step", init.step}};
  if (!init.partial) return j;
  j["partial"] = true;
  j["loaded"] = init.loaded;
  j["grown"] = init.grown;
  j["fresh"] = init.fresh;
  j["unused"] = init.unused;
  return j;
}

PolicyInitRecord policy_init_record_from_json(const Json& json, const std::string& source) {
  JsonFields fields(json, "init_from", source);
  PolicyInitRecord init;
  fields.get("checkpoint", init.checkpoint);
  fields.get("step", init.step);
  fields.get("partial", init.partial);
  fields.get("loaded", init.loaded);
  fields.get("grown", init.grown);
  fields.get("fresh", init.fresh);
  fields.get("unused", init.unused);
  fields.finish();
  return init;
}

Json to_json(const PolicyRunResult& r) {
  Json j = to_json(r.run);
  if (r.affordance) {
    const PolicyAffordanceRecord& a = *r.affordance;
    j["affordance"] = {{"from", "estimator"},
                       {"estimator", a.estimator},
                       {"checkpoint_step", a.checkpoint_step},
                       {"filter", a.filter},
                       {"label_agreement_train", a.label_agreement_train},
                       {"label_agreement_val", a.label_agreement_val}};
  }
  if (r.init) j["init_from"] = to_json(*r.init);
  if (r.run.status != RunStatus::kRunning) {
    j["best_val_loss"] = -r.run.training.best_score;
    j["train_cache_mb"] = r.train_cache_mb;
  }
  return j;
}

PolicyRunResult train_policy_run(const Json& config, const std::string& source,
                                 const TrainRunOptions& options) {
  // What the config leaves to the data is counted before anything else (a resumed run's
  // config.json has it counted already). A resumed run continues from its own last.pt,
  // whatever its config's init says.
  std::string previous_data_dir;  // a resumed run's, once its folder is open
  const auto parse = [&](const Json& j, const std::string& src) {
    PolicyTrainingConfig parsed = policy_training_config_from_json(j, src);
    std::string dir = options.data_dir.empty() ? parsed.data.dir : options.data_dir;
    if (dir.empty()) dir = previous_data_dir;
    if (parsed.model.needs_data() && !dir.empty()) {
      const std::vector<std::string> files = datasets::list_episode_files(dir);
      parsed.model = datasets::resolve_model_from_data(parsed.model, files, parsed.data,
                                                       datasets::dataset_robot(files));
      parsed.validate(src);  // what the policy settings demand of the counts now known
    }
    return parsed;
  };
  const std::string init_checkpoint =
      options.resume ? "" : checked_init_checkpoint(parse(config, source));
  RunStart start = open_run(options.out_dir, options.resume, options.group);
  previous_data_dir = start.previous_run.value("data_dir", "");
  const PolicyTrainingConfig c =
      resolve_run_config<PolicyTrainingConfig>(config, source, options.resume, start, parse);
  const TrainerConfig& trainer_config = c.train;
  if (options.cli_threads == 0 && c.compute.threads > 0) configure_threads(c.compute.threads);
  std::string device = resolve_device(c.compute.device);
  if (options.group != nullptr) device = options.group->rank_device(device);
  std::string data_dir = options.data_dir;
  if (data_dir.empty()) data_dir = start.previous_run.value("data_dir", c.data.dir);
  if (data_dir.empty()) {
    throw OptionError("data_dir",
                      "expected a dataset folder (or data.dir in the config), found none");
  }
  if (start.writer) write_json_atomic(start.config_path, to_json(c));
  PolicyData data = load_policy_data(c, start.dir, data_dir, trainer_config.base.seed, options);
  if (start.writer) write_json_atomic(run_file(start.dir, kStatsFile), to_json(data.stats));

  torch::manual_seed(trainer_config.base.seed);
  policy::ActPolicyModule module(c.model);
  PolicyRunResult result;
  if (!init_checkpoint.empty()) {
    result.init = load_init_weights(module, init_checkpoint, c.init.partial, options.progress);
  } else if (options.resume && start.previous_run.contains("init_from")) {
    result.init = policy_init_record_from_json(start.previous_run.at("init_from"),
                                               run_file(start.dir, kRunInfoFile));
  }
  // After the init weights: the checkpoint carries the statistics of its own data.
  module->normalizer->set_stats(data.stats);
  RunRecord& run = result.run;
  run.kind = "policy";
  run.run_dir = start.run_dir;
  run.model = "act";
  run.seed = trainer_config.base.seed;
  run.threads = torch_num_threads();
  run.device = device;
  run.data = data.record;
  run.torch_version = torch_version();
  run.num_params = models::count_parameters(*module->model);
  run.num_train = data.train->num_samples();
  run.num_val = data.val->num_samples();
  run.train_episodes = static_cast<int64_t>(data.split.train.size());
  run.val_episodes = static_cast<int64_t>(data.split.val.size());
  run.dataset_time_s = data.load_time_s;
  record_data_parallel(options.group, trainer_config.base.batch_size, run);
  result.affordance = data.affordance;
  if (start.writer) write_json_atomic(run_file(start.dir, kRunInfoFile), to_json(result));
  commit_run(start, options.group);
  const std::string run_path = run_file(start.dir, kRunInfoFile);

  PolicyTask task(module, *data.train, *data.val, data.stats, c.data.max_val_samples);
  record_training(run_training(task, trainer_config, trainer_options(start, options, device)), run);
  result.train_cache_mb = static_cast<double>(data.train->cached_bytes()) / (1024.0 * 1024.0);
  if (start.writer) write_json_atomic(run_path, to_json(result));
  return result;
}

}  // namespace craft::train
