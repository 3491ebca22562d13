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
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator/online_filter.h"
#include "train/classification.h"
#include "train/run_folder.h"
#include "train/split.h"
#include "train/trainer.h"

namespace craft {

namespace {

constexpr int kFailure = static_cast<int>(Affordance::kFailure);
constexpr int64_t kEvalBatch = 256;

torch::Tensor samples_tensor(const EstimatorSamples& s) {
  std::vector<int64_t> shape = {s.size()};
  shape.insert(shape.end(), s.sample_shape.begin(), s.sample_shape.end());
  // No copy: the samples outlive every tensor made from them.
  return torch::from_blob(const_cast<float*>(s.data.data()), shape, torch::kFloat);
}

torch::Tensor labels_tensor(const EstimatorSamples& s) {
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
/// complete (as OnlineEstimator): the state is no-contact there and the filter starts at the
/// first complete step.
OnlineTrace online_trace(EstimatorNet& net, const EstimatorEpisodeInfo& info,
                         const signals::TactileTransformConfig& signals, EstimatorInput input,
                         const OnlineFilterConfig& filter) {
  OnlineTrace trace;
  trace.probabilities =
      estimator_probabilities(net, episode_step_samples(info, signals, input), kEvalBatch);
  const size_t first =
      std::min(trace.probabilities.size(), static_cast<size_t>(first_complete_step(info, signals)));
  trace.first_complete_step = static_cast<int64_t>(first);
  trace.states.assign(first, static_cast<int>(Affordance::kNoContact));
  const std::vector<int> filtered =
      filter_sequence(filter, {trace.probabilities.begin() + first, trace.probabilities.end()},
                      {info.times_s.begin() + first, info.times_s.end()});
  trace.states.insert(trace.states.end(), filtered.begin(), filtered.end());
  return trace;
}

class EstimatorTask : public TrainTask {
 public:
  EstimatorTask(EstimatorNet& net, const EstimatorSamples& train, const EstimatorSamples& val)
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
  EstimatorNet& net_;
  const EstimatorSamples& val_;
  torch::Tensor x_train_;
  torch::Tensor y_train_;
  torch::Tensor x_val_;
  torch::Tensor y_val_;
};

EstimatorSampling sampling_for(const EstimatorConfig& c, bool progress) {
  EstimatorSampling s;
  s.windows_per_class = c.data.windows_per_class;
  s.val_stride_s = c.data.val_stride_s;
  s.seed = c.data.seed;
  s.cache_dir = c.data.cache_dir;
  s.workers = c.data.workers > 0 ? c.data.workers : std::max(1, torch_num_threads());
  s.progress = progress;
  return s;
}

Json counts_json(const EstimatorSamples& s) {
  const auto counts = s.label_counts();
  Json j = Json::object();
  for (int k = 0; k < kNumAffordances; ++k) j[affordance_name(k)] = counts[static_cast<size_t>(k)];
  return j;
}

}  // namespace

Json train_estimator_run(const Json& config, const std::string& source,
                         const EstimatorTrainOptions& options) {
  const RunStart start = open_run(options.out_dir, options.resume);
  const std::string& run_dir = start.dir;
  const EstimatorConfig c = resolve_run_config<EstimatorConfig>(
      config, source, options.resume, start,
      [](const Json& j, const std::string& src) { return estimator_config_from_json(j, src); });
  if (options.cli_threads == 0 && c.compute.threads > 0) configure_threads(c.compute.threads);
  const std::string device = resolve_device(c.compute.device);
  std::string data_dir = options.data_dir;
  if (data_dir.empty()) data_dir = start.previous_run.value("data_dir", std::string());
  if (data_dir.empty()) throw UsageError("--data: expected a dataset folder, found none");
  write_json_atomic(start.config_path, to_json(c));

  const auto data_start = std::chrono::steady_clock::now();
  const auto infos = scan_estimator_episodes(data_dir);
  std::vector<std::string> names, strata;
  for (const auto& info : infos) {
    names.push_back(info.name);
    strata.push_back(info.torque_condition);
  }
  const EpisodeSplit split = run_episode_split(run_dir, options.resume, names, strata,
                                               c.data.val_fraction, c.data.seed, data_dir);
  const EstimatorInput input = estimator_input_for(c.model);
  const EstimatorSampling sampling = sampling_for(c, options.progress);
  const EstimatorSamples train =
      build_estimator_samples(infos, split.train, c.signals, input, true, sampling, "train");
  const EstimatorSamples val =
      build_estimator_samples(infos, split.val, c.signals, input, false, sampling, "val");
  const double data_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - data_start).count();

  // The model's initial weights come from the global generator: seed it first.
  torch::manual_seed(c.train.base.seed);
  EstimatorNet net = make_estimator_net(c.model, train.sample_shape);
  if (!options.resume) net.fit_normalization(samples_tensor(train));

  Json run = {{"kind", "estimator"},
              {"model", enum_name(c.model.type)},
              {"seed", c.train.base.seed},
              {"data_seed", c.data.seed},
              {"threads", torch_num_threads()},
              {"device", device},
              {"data_dir", data_dir},
              {"craft_version", CRAFT_VERSION},
              {"torch_version", torch_version()},
              {"sample_shape", train.sample_shape},
              {"num_params", count_parameters(*net.module)},
              {"num_train", train.size()},
              {"num_val", val.size()},
              {"train_label_counts", counts_json(train)},
              {"val_label_counts", counts_json(val)},
              {"train_episodes", split.train.size()},
              {"val_episodes", split.val.size()},
              {"dataset_time_s", data_time_s},
              {"status", "running"}};
  const std::string run_path = run_file(run_dir, kRunInfoFile);
  write_json_atomic(run_path, run);

  EstimatorTask task(net, train, val);
  TrainerOptions trainer;
  trainer.run_dir = run_dir;
  trainer.resume = options.resume;
  trainer.device = device;
  trainer.progress = options.progress;
  trainer.stop_at_step = options.stop_at_step;
  const TrainSummary summary = run_training(task, c.train, trainer);
  run["status"] = summary.finished ? "finished" : "stopped";
  run["steps"] = summary.steps;
  run["total_steps"] = summary.total_steps;
  run["steps_per_epoch"] = summary.steps_per_epoch;
  run["best_step"] = summary.best_step;
  run["best_score"] = summary.best_score;
  run["train_time_s"] = summary.train_time_s;
  run["last_validation"] = {{"loss", summary.last_validation.loss},
                            {"score", summary.last_validation.score},
                            {"metrics", summary.last_validation.metrics}};
  write_json_atomic(run_path, run);
  return run;
}

Json evaluate_estimator_run(const EstimatorEvalOptions& options, std::string* table) {
  const std::string& run_dir = options.run_dir;
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  demand_trained_run(run_dir);
  const EstimatorConfig c = estimator_config_from_json(load_json_file(config_path), config_path);
  const Json run = load_json_file(run_file(run_dir, kRunInfoFile));
  const EpisodeSplit split = read_split(run_file(run_dir, kRunSplitFile));
  const std::string data_dir =
      options.data_dir.empty() ? run.value("data_dir", std::string()) : options.data_dir;
  const auto infos = scan_estimator_episodes(data_dir, split.val);
  const EstimatorInput input = estimator_input_for(c.model);
  const EstimatorSamples val = build_estimator_samples(infos, split.val, c.signals, input, false,
                                                       sampling_for(c, options.progress), "val");
  const auto trained_shape = run.at("sample_shape").get<std::vector<int64_t>>();
  if (val.sample_shape != trained_shape) {
    throw Error(data_dir + ": expected samples " + shape_string(trained_shape) +
                " as in training, found " + shape_string(val.sample_shape) +
                " (another tactile rate?)");
  }
  EstimatorNet net = make_estimator_net(c.model, val.sample_shape);
  const int64_t checkpoint_step =
      load_checkpoint_weights(*net.module, run_file(run_dir, kRunBestCheckpoint));
  const auto probs = estimator_probabilities(net, val, kEvalBatch);
  const ConfusionMatrix matrix = confusion_of(val.labels, probs);

  Json eval = classification_json(matrix);
  eval["model"] = enum_name(c.model.type);
  eval["num_params"] = count_parameters(*net.module);
  eval["checkpoint"] = {{"file", kRunBestCheckpoint}, {"step", checkpoint_step}};
  eval["data_dir"] = data_dir;
  eval["num_episodes"] = split.val.size();
  eval["val_stride_s"] = c.data.val_stride_s;

  if (options.online) {
    std::vector<OnlineEpisode> episodes;
    // The unfiltered per-step probabilities go to online_steps.jsonl (one held-out episode per
    // line), so filter settings can be studied without running the network again.
    std::string steps_jsonl;
    Progress progress("online eval", static_cast<int64_t>(infos.size()), "episode",
                      options.progress);
    for (const auto& info : infos) {
      const OnlineTrace trace = online_trace(net, info, c.signals, input, c.online);
      OnlineEpisode e;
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
    eval["online"] = online_metrics(episodes, c.online);
  }
  write_json_atomic(run_file(run_dir, "eval.json"), eval);
  const std::string title = std::string(enum_name(c.model.type)) + " (" +
                            std::to_string(count_parameters(*net.module)) +
                            " params), held-out episodes";
  write_confusion_png(run_file(run_dir, "confusion.png"), matrix, title);
  if (table != nullptr) *table = confusion_table_text(matrix, title);
  return eval;
}

EstimatedAffordance estimate_affordance_states(const std::string& run_dir,
                                               const std::vector<std::string>& episode_paths,
                                               const Json& filter_overrides, bool progress) {
  demand_trained_run(run_dir);
  const std::string config_path = run_file(run_dir, kRunConfigFile);
  const EstimatorConfig c = estimator_config_from_json(load_json_file(config_path), config_path);
  Json filter_json = to_json(c.online);
  if (!filter_overrides.is_object()) {
    throw Error(run_dir + ": filter overrides: expected a JSON object, found " +
                filter_overrides.dump());
  }
  for (const auto& [key, value] : filter_overrides.items()) filter_json[key] = value;
  // A bad override is blamed on the overrides, not on the run's config.
  const OnlineFilterConfig filter = online_filter_config_from_json(JsonFields(
      filter_json, "online",
      filter_overrides.empty() ? config_path
                               : config_path + " with the filter " + filter_overrides.dump()));

  const auto trained_shape = load_json_file(run_file(run_dir, kRunInfoFile))
                                 .at("sample_shape")
                                 .get<std::vector<int64_t>>();
  const EstimatorInput input = estimator_input_for(c.model);
  EstimatorNet net = make_estimator_net(c.model, trained_shape);
  EstimatedAffordance out;
  out.checkpoint_step = load_checkpoint_weights(*net.module, run_file(run_dir, kRunBestCheckpoint));
  out.filter = to_json(filter);

  int64_t agree = 0, total = 0;
  Progress bar("estimated z", static_cast<int64_t>(episode_paths.size()), "episode", progress);
  for (const std::string& path : episode_paths) {
    const std::filesystem::path p(path);
    const auto infos = scan_estimator_episodes(p.parent_path().string(), {p.filename().string()});
    CRAFT_DEMAND(infos.size() == 1, "estimate_affordance_states: one episode per path");
    const EstimatorEpisodeInfo& info = infos.front();
    const auto shape = estimator_sample_shape(c.signals, info.tactile_rate_hz, input);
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

Json estimator_parameter_report(const Json& config, const std::string& source) {
  const EstimatorConfig c = estimator_config_from_json(config, source);
  const double rate_hz = c.signals.tactile_rate_hz > 0 ? c.signals.tactile_rate_hz : 1000.0;
  const auto shape = estimator_sample_shape(c.signals, rate_hz, estimator_input_for(c.model));
  const EstimatorNet net = make_estimator_net(c.model, shape);
  Json report = parameter_report(*net.module);
  report["model"] = enum_name(c.model.type);
  report["input_shape"] = shape;
  report["assumed_tactile_rate_hz"] = rate_hz;
  return report;
}

}  // namespace craft
