#include "train/estimator_run.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "core/compute.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/torch_info.h"
#include "datasets/estimator_dataset.h"
#include "distributed/group.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "train/classification.h"
#include "train/data_checks.h"
#include "train/run_folder.h"
#include "train/split.h"
#include "train/train_config.h"
#include "train/trainer.h"

namespace craft::train {

namespace {

constexpr int kFailure = static_cast<int>(Affordance::kFailure);
constexpr int64_t kEvalBatch = 256;

torch::Tensor samples_tensor(const estimator::EstimatorSamples& s) {
  std::vector<int64_t> shape = {s.size()};
  shape.insert(shape.end(), s.sample_shape.begin(), s.sample_shape.end());
  // No copy: the samples outlive every tensor made from them.
  return torch::from_blob(const_cast<float*>(s.data.data()), shape, torch::kFloat);
}

torch::Tensor labels_tensor(const estimator::EstimatorSamples& s) {
  return torch::tensor(std::vector<int64_t>(s.labels.begin(), s.labels.end()), torch::kLong);
}

ConfusionMatrix confusion_of(const std::vector<uint8_t>& truth,
                             const std::vector<std::array<float, kNumAffordances>>& probs) {
  ConfusionMatrix m(affordance_names());
  for (size_t i = 0; i < truth.size(); ++i) {
    const auto& p = probs[i];
    m.add(truth[i], static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin()));
  }
  return m;
}

void demand_trained_run(const std::string& run_dir) {
  for (const char* needed : {kRunConfigFile, kRunInfoFile, kRunSplitFile, kRunBestCheckpoint}) {
    if (!path_exists(run_file(run_dir, needed))) {
      throw Error(run_dir + ": expected a trained run folder with " + std::string(needed) +
                  ", found none");
    }
  }
}

struct OnlineTrace {
  std::vector<std::array<float, kNumAffordances>> probabilities;  ///< [T] unfiltered
  int64_t first_complete_step = 0;
  std::vector<int> states;  ///< [T] confirmed
};

/// One episode as the streaming estimator sees it. No estimate before the input history is
/// complete: the state is no-contact there and the filter starts at the
/// first complete step.
OnlineTrace online_trace(estimator::EstimatorNet& net, const datasets::EstimatorEpisodeInfo& info,
                         const signals::TactileTransformConfig& signals,
                         estimator::EstimatorInput input,
                         const estimator::OnlineFilterConfig& filter) {
  OnlineTrace trace;
  trace.probabilities = estimator::estimator_probabilities(
      net, datasets::episode_step_samples(info, signals, input), kEvalBatch);
  const size_t first = std::min(trace.probabilities.size(),
                                static_cast<size_t>(datasets::first_complete_step(info, signals)));
  trace.first_complete_step = static_cast<int64_t>(first);
  trace.states.assign(first, static_cast<int>(Affordance::kNoContact));
  const std::vector<int> filtered = estimator::filter_sequence(
      filter, {trace.probabilities.begin() + first, trace.probabilities.end()},
      {info.times_s.begin() + first, info.times_s.end()});
  trace.states.insert(trace.states.end(), filtered.begin(), filtered.end());
  return trace;
}

/// What the split balances: the torque condition, or for data that names none (a robot's own
/// recordings) the outcome, so that validation holds failures whenever training does.
std::string split_stratum(const datasets::EstimatorEpisodeInfo& info) {
  if (!info.torque_condition.empty()) return info.torque_condition;
  const bool failed =
      std::find(info.labels.begin(), info.labels.end(), kFailure) != info.labels.end();
  return failed ? "failure" : "no failure";
}

class EstimatorTask : public TrainTask {
 public:
  EstimatorTask(estimator::EstimatorNet& net, const estimator::EstimatorSamples& train,
                const estimator::EstimatorSamples& val)
      : net_(net),
        val_(val),
        x_train_(samples_tensor(train)),
        y_train_(labels_tensor(train)),
        x_val_(samples_tensor(val)),
        y_val_(labels_tensor(val)) {}

  torch::nn::Module& module() override { return *net_.module; }
  int64_t num_train_samples() const override { return x_train_.size(0); }

  torch::Tensor train_loss(const torch::Tensor& indices, const torch::Device& device) override {
    const torch::Tensor x = x_train_.index_select(0, indices).to(device);
    const torch::Tensor y = y_train_.index_select(0, indices).to(device);
    return torch::nn::functional::cross_entropy(net_.forward(x), y);
  }

  Validation validate(const torch::Device& device) override {
    double loss_sum = 0.0;
    std::vector<std::array<float, kNumAffordances>> probs(static_cast<size_t>(x_val_.size(0)));
    for (int64_t begin = 0; begin < x_val_.size(0); begin += kEvalBatch) {
      const int64_t end = std::min(x_val_.size(0), begin + kEvalBatch);
      const torch::Tensor logits = net_.forward(x_val_.slice(0, begin, end).to(device));
      const torch::Tensor y = y_val_.slice(0, begin, end).to(device);
      loss_sum +=
          torch::nn::functional::cross_entropy(
              logits, y, torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum))
              .item<double>();
      const torch::Tensor p = torch::softmax(logits, 1).to(torch::kCPU).contiguous();
      const float* data = p.data_ptr<float>();
      for (int64_t i = begin; i < end; ++i) {
        for (int k = 0; k < kNumAffordances; ++k) {
          probs[static_cast<size_t>(i)][static_cast<size_t>(k)] =
              data[(i - begin) * kNumAffordances + k];
        }
      }
    }
    const ConfusionMatrix m = confusion_of(val_.labels, probs);
    Validation v;
    v.loss = loss_sum / static_cast<double>(std::max<int64_t>(1, x_val_.size(0)));
    // Failure recall decides whether recovery triggers, so it weighs as much as accuracy.
    v.score = 0.5 * (m.accuracy() + m.recall(kFailure));
    v.metrics = {{"accuracy", m.accuracy()},
                 {"failure_recall", m.recall(kFailure)},
                 {"failure_precision", m.precision(kFailure)}};
    return v;
  }

 private:
  estimator::EstimatorNet& net_;
  const estimator::EstimatorSamples& val_;
  torch::Tensor x_train_;
  torch::Tensor y_train_;
  torch::Tensor x_val_;
  torch::Tensor y_val_;
};

datasets::EstimatorSampling sampling_for(const estimator::EstimatorConfig& c, bool progress) {
  datasets::EstimatorSampling s;
  s.windows_per_class = c.data.windows_per_class;
  s.val_stride_s = c.data.val_stride_s;
  s.seed = c.data.seed;
  s.cache_dir = c.data.cache_dir;
  s.workers = c.data.workers > 0 ? c.data.workers : std::max(1, torch_num_threads());
  s.progress = progress;
  return s;
}

std::array<int64_t, kNumAffordances> label_counts(const estimator::EstimatorSamples& s) {
  const auto counts = s.label_counts();
  std::array<int64_t, kNumAffordances> out{};
  for (int k = 0; k < kNumAffordances; ++k)
    out[static_cast<size_t>(k)] = counts[static_cast<size_t>(k)];
  return out;
}

}  // namespace

Json to_json(const EstimatorRunResult& r) {
  Json j = to_json(r.run);
  j["data_seed"] = r.data_seed;
  j["train_label_counts"] = counts_by_affordance(r.train_label_counts);
  j["val_label_counts"] = counts_by_affordance(r.val_label_counts);
  if (r.run.status != RunStatus::kRunning) {
    j["best_score"] = r.run.training.best_score;
    j["last_validation"]["score"] = r.run.training.last_validation.score;
  }
  return j;
}

EstimatorRunResult train_estimator_run(const Json& config, const std::string& source,
                                       const TrainRunOptions& options) {
  RunStart start = open_run(options.out_dir, options.resume, options.group);
  const std::string& run_dir = start.dir;  // the staging folder until commit_run
  const EstimatorTrainingConfig c = resolve_run_config<EstimatorTrainingConfig>(
      config, source, options.resume, start, [](const Json& j, const std::string& src) {
        return estimator_training_config_from_json(j, src);
      });
  if (options.cli_threads == 0 && c.compute.threads > 0) configure_threads(c.compute.threads);
  std::string device = resolve_device(c.compute.device);
  if (options.group != nullptr) device = options.group->rank_device(device);
  std::string data_dir = options.data_dir;
  if (data_dir.empty()) data_dir = start.previous_run.value("data_dir", std::string());
  if (data_dir.empty()) throw OptionError("data_dir", "expected a dataset folder, found none");
  if (start.writer) write_json_atomic(start.config_path, to_json(c));

  const auto data_start = std::chrono::steady_clock::now();
  const auto infos = datasets::scan_estimator_episodes(data_dir);
  std::vector<std::string> names, strata;
  for (const auto& info : infos) {
    names.push_back(info.name);
    strata.push_back(split_stratum(info));
  }
  // Every problem of the data under this config at once, before the transforms.
  std::vector<std::string> problems;
  EpisodeSplit split;
  add_problem_of(
      [&] {
        split = run_episode_split(run_dir, options.resume, names, strata, c.data.val_fraction,
                                  c.data.seed, data_dir, options.group);
      },
      problems);
  add_estimator_data_problems(infos, split, c, problems);
  throw_data_problems(data_dir, problems);
  require_same_run(options.group, to_json(c), data_dir, names);
  const estimator::EstimatorInput input = estimator::estimator_input_for(c.model);
  const datasets::EstimatorSampling sampling = sampling_for(c, options.progress);
  const estimator::EstimatorSamples train = datasets::build_estimator_samples(
      infos, split.train, c.signals, input, true, sampling, "train");
  const estimator::EstimatorSamples val =
      datasets::build_estimator_samples(infos, split.val, c.signals, input, false, sampling, "val");
  const double data_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - data_start).count();

  // The model's initial weights come from the global generator: seed it first.
  torch::manual_seed(c.train.base.seed);
  estimator::EstimatorNet net = estimator::make_estimator_net(c.model, train.sample_shape);
  if (!options.resume) net.fit_normalization(samples_tensor(train));

  EstimatorRunResult result;
  RunRecord& run = result.run;
  run.kind = "estimator";
  run.run_dir = start.run_dir;
  run.model = enum_name(c.model.type);
  run.seed = c.train.base.seed;
  run.threads = torch_num_threads();
  run.device = device;
  run.data.data_dir = data_dir;
  run.data.control_rate_hz = infos.front().control_rate_hz;
  run.data.tactile_rate_hz = infos.front().tactile_rate_hz;
  run.data.robot = infos.front().robot;
  for (const auto& info : infos) widen_command_ranges(run.data.command_ranges, info.command_ranges);
  run.data.sample_shape = train.sample_shape;
  run.data.tactile_geometry = infos.front().geometry;
  run.torch_version = torch_version();
  run.num_params = models::count_parameters(*net.module);
  run.num_train = train.size();
  run.num_val = val.size();
  run.train_episodes = static_cast<int64_t>(split.train.size());
  run.val_episodes = static_cast<int64_t>(split.val.size());
  run.dataset_time_s = data_time_s;
  record_data_parallel(options.group, c.train.base.batch_size, run);
  result.data_seed = c.data.seed;
  result.train_label_counts = label_counts(train);
  result.val_label_counts = label_counts(val);
  if (start.writer) write_json_atomic(run_file(run_dir, kRunInfoFile), to_json(result));
  commit_run(start, options.group);
  const std::string run_path = run_file(start.dir, kRunInfoFile);

  EstimatorTask task(net, train, val);
  record_training(run_training(task, c.train, trainer_options(start, options, device)), run);
  if (start.writer) write_json_atomic(run_path, to_json(result));
  return result;
}

namespace {

/// The filtered z at every step of the held-out episodes, scored; the unfiltered per-step
/// probabilities go to online_steps.jsonl (one held-out episode per line), so filter settings
/// can be studied without running the network again.
estimator::OnlineMetrics online_evaluation(estimator::EstimatorNet& net,
                                           const std::vector<datasets::EstimatorEpisodeInfo>& infos,
                                           const estimator::EstimatorConfig& c,
                                           const estimator::EstimatorInput& input,
                                           const std::string& run_dir, bool show_progress) {
  std::vector<estimator::OnlineEpisode> episodes;
  std::string steps_jsonl;
  Progress progress("online eval", static_cast<int64_t>(infos.size()), "episode", show_progress);
  for (const auto& info : infos) {
    const OnlineTrace trace = online_trace(net, info, c.signals, input, c.online);
    estimator::OnlineEpisode e;
    e.name = info.name;
    e.torque_condition = info.torque_condition;
    e.times_s = info.times_s;
    e.truth = info.labels;
    e.states = trace.states;
    steps_jsonl += Json{{"name", e.name},
                        {"torque_condition", e.torque_condition},
                        {"t_s", e.times_s},
                        {"truth", e.truth},
                        {"first_complete_step", trace.first_complete_step},
                        {"probabilities", trace.probabilities},
                        {"states", e.states}}
                       .dump() +
                   "\n";
    episodes.push_back(std::move(e));
    progress.update(static_cast<int64_t>(episodes.size()));
  }
  progress.finish();
  write_file_atomic(run_file(run_dir, "online_steps.jsonl"), steps_jsonl);
  return estimator::online_metrics(episodes, c.online);
}

}  // namespace

Json to_json(const EstimatorEvaluation& e) {
  Json j = classification_json(e.matrix);
  j["model"] = e.model;
  j["num_params"] = e.num_params;
  j["checkpoint"] = {{"file", kRunBestCheckpoint}, {"step", e.checkpoint_step}};
  j["data_dir"] = e.data_dir;
  j["episodes"] = e.test_set ? "every episode of data_dir (a test set)"
                             : "the run's held-out episodes (split.json)";
  j["num_episodes"] = e.num_episodes;
  j["val_stride_s"] = e.val_stride_s;
  if (e.online) j["online"] = to_json(*e.online);
  return j;
}

std::string evaluation_title(const EstimatorEvaluation& e) {
  return e.model + " (" + std::to_string(e.num_params) + " params), " +
         (e.test_set ? "test episodes" : "held-out episodes");
}

EstimatorEvaluation evaluate_estimator_run(const EstimatorEvalOptions& options) {
  const std::string& run_dir = options.run_dir;
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  demand_trained_run(run_dir);
  const estimator::EstimatorConfig c =
      estimator::estimator_config_from_json(load_json_file(config_path), config_path);
  const Json run = load_json_file(run_file(run_dir, kRunInfoFile));
  const bool test = !options.test_dir.empty();
  const std::string data_dir = test                       ? options.test_dir
                               : options.data_dir.empty() ? run.value("data_dir", std::string())
                                                          : options.data_dir;
  std::vector<std::string> names;
  if (test) {
    for (const std::string& file : datasets::list_episode_files(data_dir))
      names.push_back(base_name(file));
  } else {
    names = read_split(run_file(run_dir, kRunSplitFile)).val;
  }
  const auto infos = datasets::scan_estimator_episodes(data_dir, names);
  const estimator::EstimatorInput input = estimator::estimator_input_for(c.model);
  const estimator::EstimatorSamples val =
      datasets::build_estimator_samples(infos, names, c.signals, input, false,
                                        sampling_for(c, options.progress), test ? "test" : "val");
  const auto trained_shape = run.at("sample_shape").get<std::vector<int64_t>>();
  if (val.sample_shape != trained_shape) {
    throw Error(data_dir + ": expected samples " + shape_string(trained_shape) +
                " as in training, found " + shape_string(val.sample_shape) +
                " (another tactile rate?)");
  }
  estimator::EstimatorNet net = estimator::make_estimator_net(c.model, val.sample_shape);
  const int64_t checkpoint_step =
      models::load_checkpoint_weights(*net.module, run_file(run_dir, kRunBestCheckpoint));
  const auto probs = estimator::estimator_probabilities(net, val, kEvalBatch);
  EstimatorEvaluation eval;
  eval.model = enum_name(c.model.type);
  eval.num_params = models::count_parameters(*net.module);
  eval.checkpoint_step = checkpoint_step;
  eval.data_dir = data_dir;
  eval.test_set = test;
  eval.num_episodes = static_cast<int64_t>(names.size());
  eval.val_stride_s = c.data.val_stride_s;
  eval.matrix = confusion_of(val.labels, probs);
  if (options.online) {
    eval.online = online_evaluation(net, infos, c, input, run_dir, options.progress);
  }
  write_json_atomic(run_file(run_dir, "eval.json"), to_json(eval));
  write_confusion_png(run_file(run_dir, "confusion.png"), eval.matrix, evaluation_title(eval));
  return eval;
}

EstimatedAffordance estimate_affordance_states(const std::string& run_dir,
                                               const std::vector<std::string>& episode_paths,
                                               const Json& filter_overrides, bool progress) {
  demand_trained_run(run_dir);
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  const estimator::EstimatorConfig c =
      estimator::estimator_config_from_json(load_json_file(config_path), config_path);
  Json filter_json = to_json(c.online);
  if (!filter_overrides.is_object()) {
    throw Error(run_dir + ": filter overrides: expected a JSON object, found " +
                filter_overrides.dump());
  }
  for (const auto& [key, value] : filter_overrides.items()) filter_json[key] = value;
  // A bad override is blamed on the overrides, not on the run's config.
  const estimator::OnlineFilterConfig filter = estimator::online_filter_config_from_json(JsonFields(
      filter_json, "online",
      filter_overrides.empty() ? config_path
                               : config_path + " with the filter " + filter_overrides.dump()));

  const auto trained_shape = load_json_file(run_file(run_dir, kRunInfoFile))
                                 .at("sample_shape")
                                 .get<std::vector<int64_t>>();
  const estimator::EstimatorInput input = estimator::estimator_input_for(c.model);
  estimator::EstimatorNet net = estimator::make_estimator_net(c.model, trained_shape);
  EstimatedAffordance out;
  out.checkpoint_step =
      models::load_checkpoint_weights(*net.module, run_file(run_dir, kRunBestCheckpoint));
  out.filter = to_json(filter);

  int64_t agree = 0, total = 0;
  Progress bar("estimated z", static_cast<int64_t>(episode_paths.size()), "episode", progress);
  for (const std::string& path : episode_paths) {
    const std::filesystem::path p(path);
    const auto infos =
        datasets::scan_estimator_episodes(p.parent_path().string(), {p.filename().string()});
    CRAFT_DEMAND(infos.size() == 1, "estimate_affordance_states: one episode per path");
    const datasets::EstimatorEpisodeInfo& info = infos.front();
    const auto shape =
        estimator::estimator_sample_shape(c.signals, info.tactile_rate_hz, info.geometry, input);
    if (shape != trained_shape) {
      throw Error(path + ": expected estimator samples " + shape_string(trained_shape) + " as " +
                  run_dir + " trained on, found " + shape_string(shape) + " at its " +
                  std::to_string(info.tactile_rate_hz) + " Hz tactile rate");
    }
    const OnlineTrace trace = online_trace(net, info, c.signals, input, filter);
    std::vector<uint8_t> states(trace.states.begin(), trace.states.end());
    for (size_t t = 0; t < states.size(); ++t) agree += states[t] == info.labels[t] ? 1 : 0;
    total += static_cast<int64_t>(states.size());
    out.states.push_back(std::move(states));
    bar.update(static_cast<int64_t>(out.states.size()));
  }
  bar.finish();
  out.label_agreement = total > 0 ? static_cast<double>(agree) / static_cast<double>(total) : 0.0;
  return out;
}

EstimatorParameterReport estimator_parameter_report(const Json& config, const std::string& source) {
  const estimator::EstimatorConfig c = estimator::estimator_config_from_json(config, source);
  EstimatorParameterReport report;
  report.assumed_tactile_rate_hz =
      c.signals.tactile_rate_hz > 0 ? c.signals.tactile_rate_hz : 1000.0;
  report.input_shape = estimator::estimator_sample_shape(c.signals, report.assumed_tactile_rate_hz,
                                                         paper_tactile_geometry(),
                                                         estimator::estimator_input_for(c.model));
  report.parameters =
      models::parameter_report(*estimator::make_estimator_net(c.model, report.input_shape).module);
  report.model = enum_name(c.model.type);
  return report;
}

Json to_json(const EstimatorParameterReport& report) {
  Json j = to_json(report.parameters);
  j["model"] = report.model;
  j["input_shape"] = report.input_shape;
  j["assumed_tactile_rate_hz"] = report.assumed_tactile_rate_hz;
  return j;
}

}  // namespace craft::train
