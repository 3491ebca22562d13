#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

#include "core/fs.h"
#include "core/ndarray.h"
#include "core/progress.h"
#include "train/run_folder.h"

namespace craft {

namespace {

// A fresh generator per epoch: shuffling needs no saved state, so a resume mid-epoch sees
// the same order as an uninterrupted run.
torch::Tensor epoch_permutation(uint64_t seed, int64_t epoch, int64_t n) {
  const uint64_t mixed = seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(epoch) + 1;
  auto generator = at::detail::createCPUGenerator(mixed);
  return torch::randperm(n, generator, torch::TensorOptions().dtype(torch::kLong));
}

double learning_rate(const TrainerConfig& config, int64_t step, int64_t total) {
  const double lr = config.base.lr;
  if (step < config.warmup_steps) {
    return lr * static_cast<double>(step + 1) / static_cast<double>(config.warmup_steps);
  }
  if (config.schedule == LrSchedule::kConstant) return lr;
  const int64_t span = std::max<int64_t>(1, total - config.warmup_steps);
  const double progress =
      std::min(1.0, static_cast<double>(step - config.warmup_steps) / static_cast<double>(span));
  return lr * 0.5 * (1.0 + std::cos(M_PI * progress));
}

struct LoopState {
  int64_t step = 0;
  double best_score = -std::numeric_limits<double>::infinity();
  int64_t best_step = 0;
  double log_loss_sum = 0.0;
  std::map<std::string, double> log_part_sums;  ///< TrainTask::last_loss_parts over the interval
  int64_t log_count = 0;
  double val_loss_sum = 0.0;
  int64_t val_count = 0;
  double elapsed_s = 0.0;  ///< loop time summed over sessions
  /// Every member but best_score, which to_json writes as null until a validation sets it.
  /// log_part_sums is absent in checkpoints from before loss parts were logged.
  template <class V>
  void fields(V& v) {
    v("step", step);
    v("best_step", best_step);
    v("log_loss_sum", log_loss_sum);
    v("log_part_sums", log_part_sums);
    v("log_count", log_count);
    v("val_loss_sum", val_loss_sum);
    v("val_count", val_count);
    v("elapsed_s", elapsed_s);
  }

  /// Counts an optimizer step and its loss into the logging and validation intervals.
  void add_step(double loss, const std::map<std::string, double>& parts) {
    ++step;
    log_loss_sum += loss;
    for (const auto& [name, value] : parts) log_part_sums[name] += value;
    ++log_count;
    val_loss_sum += loss;
    ++val_count;
  }
};

Json to_json(const LoopState& s) {
  Json j = write_fields(s);
  // -inf (no validation yet) has no JSON number.
  j["best_score"] = std::isfinite(s.best_score) ? Json(s.best_score) : Json(nullptr);
  return j;
}

LoopState loop_state_from_json(const Json& j) {
  LoopState s;
  JsonFields fields(j, "meta", "last.pt");
  read_fields(fields, s);
  const Json& best = fields.raw("best_score");
  if (!best.is_null()) s.best_score = best.get<double>();
  fields.finish();
  return s;
}

void save_checkpoint(const std::string& path, torch::nn::Module& module,
                     torch::optim::Optimizer& optimizer, const LoopState& state) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model_archive;
  module.save(model_archive);
  archive.write("model", model_archive);
  torch::serialize::OutputArchive optimizer_archive;
  optimizer.save(optimizer_archive);
  archive.write("optimizer", optimizer_archive);
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  {
    std::lock_guard<std::mutex> lock(generator.mutex());
    archive.write("rng_state", generator.get_state());
  }
  archive.write("meta", c10::IValue(to_json(state).dump()));
  // Into memory first: libtorch's file writer throws from its destructor when the disk fills
  // up, which ends the process. write_file_atomic reports it and keeps the previous file.
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

// AdamW groups from the task's, checking that they cover every trainable parameter once:
// a parameter left out would silently never train.
std::vector<torch::optim::OptimizerParamGroup> optimizer_groups(TrainTask& task,
                                                                const TrainConfig& tc,
                                                                std::vector<double>& base_lrs) {
  std::map<const void*, int> seen;
  std::vector<torch::optim::OptimizerParamGroup> groups;
  for (const ParameterGroup& group : task.parameter_groups()) {
    if (group.parameters.empty()) continue;
    for (const auto& p : group.parameters) ++seen[p.unsafeGetTensorImpl()];
    const double lr = group.lr < 0 ? tc.lr : group.lr;
    base_lrs.push_back(lr);
    groups.emplace_back(group.parameters,
                        std::make_unique<torch::optim::AdamWOptions>(
                            torch::optim::AdamWOptions(lr).weight_decay(tc.weight_decay)));
  }
  for (const auto& p : task.module().named_parameters()) {
    if (!p.value().requires_grad()) continue;
    const auto it = seen.find(p.value().unsafeGetTensorImpl());
    const int count = it == seen.end() ? 0 : it->second;
    CRAFT_DEMAND(count == 1, "train: parameter '" + p.key() + "' is in " + std::to_string(count) +
                                 " optimizer groups, expected 1");
  }
  return groups;
}

}  // namespace

std::vector<ParameterGroup> TrainTask::parameter_groups() {
  return {ParameterGroup{module().parameters(), -1.0}};
}

namespace {

/// Restores the module, the optimizer, the global generator and the loop state from last.pt.
void resume_from(const std::string& last_path, const torch::Device& device,
                 torch::nn::Module& module, torch::optim::Optimizer& optimizer, LoopState& state) {
  auto archive = open_checkpoint(last_path, device);
  load_model_part(archive, module, last_path);
  torch::serialize::InputArchive optimizer_archive;
  archive.read("optimizer", optimizer_archive);
  optimizer.load(optimizer_archive);
  torch::Tensor rng;
  archive.read("rng_state", rng);
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(rng.to(torch::kCPU));
  c10::IValue meta;
  archive.read("meta", meta);
  state = loop_state_from_json(Json::parse(meta.toStringRef()));
}

/// One optimizer step on a batch; returns its loss. Error (naming the step and `last_path`,
/// which keeps the last good save) when the loss or the gradient norm is not finite.
double optimizer_step(TrainTask& task, torch::optim::Optimizer& optimizer, const TrainConfig& tc,
                      const torch::Tensor& indices, const torch::Device& device,
                      const LoopState& state, int64_t epoch, const std::string& last_path,
                      double& grad_norm) {
  torch::nn::Module& module = task.module();
  module.train();
  optimizer.zero_grad();
  torch::Tensor loss = task.train_loss(indices, device);
  const double loss_value = loss.item<double>();
  if (!std::isfinite(loss_value)) {
    throw Error("train: the loss became non-finite (" + std::to_string(loss_value) + ") at step " +
                std::to_string(state.step + 1) + " (epoch " + std::to_string(epoch + 1) +
                "); training stopped. " + last_path +
                " keeps the last good save; lower train.lr or check the data for NaN/Inf");
  }
  loss.backward();
  std::vector<torch::Tensor> parameters = module.parameters();
  const double clip =
      tc.grad_clip_norm > 0 ? tc.grad_clip_norm : std::numeric_limits<double>::infinity();
  grad_norm = torch::nn::utils::clip_grad_norm_(parameters, clip);
  if (!std::isfinite(grad_norm)) {
    throw Error("train: the gradient norm became non-finite at step " +
                std::to_string(state.step + 1) + "; training stopped. " + last_path +
                " keeps the last good save; lower train.lr");
  }
  optimizer.step();
  return loss_value;
}

/// Scales every group's base learning rate by the schedule's factor.
void set_learning_rates(torch::optim::Optimizer& optimizer, const std::vector<double>& base_lrs,
                        double scale) {
  for (size_t g = 0; g < optimizer.param_groups().size(); ++g) {
    static_cast<torch::optim::AdamWOptions&>(optimizer.param_groups()[g].options())
        .lr(base_lrs[g] * scale);
  }
}

/// A validation pass, logged; the running training loss of the line restarts.
Validation validate_and_log(TrainTask& task, const torch::Device& device, int64_t epoch_number,
                            const std::function<double()>& elapsed_s, LoopState& state,
                            MetricsLog& log) {
  task.module().eval();
  Validation v;
  {
    torch::NoGradGuard no_grad;
    v = task.validate(device);
  }
  Json record = {
      {"step", state.step},
      {"epoch", epoch_number},
      {"loss", state.val_loss_sum / static_cast<double>(std::max<int64_t>(1, state.val_count))},
      {"val_loss", v.loss},
      {"val_score", v.score},
      {"elapsed_s", elapsed_s()}};
  for (auto it = v.metrics.begin(); it != v.metrics.end(); ++it) {
    record["val_" + it.key()] = it.value();
  }
  log.append(record);
  state.val_loss_sum = 0.0;
  state.val_count = 0;
  return v;
}

/// The training line of metrics.jsonl over the logging interval, which then restarts.
Json training_line(LoopState& state, int64_t epoch_number, double lr, double grad_norm,
                   int64_t batch, double interval_s, double elapsed_s) {
  const double count = static_cast<double>(state.log_count);
  Json line = {{"step", state.step}, {"epoch", epoch_number}, {"loss", state.log_loss_sum / count}};
  for (const auto& [name, sum] : state.log_part_sums) line[name] = sum / count;
  line["lr"] = lr;
  line["grad_norm"] = grad_norm;
  line["samples_per_s"] =
      interval_s > 0 ? static_cast<double>(state.log_count * batch) / interval_s : 0.0;
  line["elapsed_s"] = elapsed_s;
  state.log_loss_sum = 0.0;
  state.log_part_sums.clear();
  state.log_count = 0;
  return line;
}

}  // namespace

TrainSummary run_training(TrainTask& task, const TrainerConfig& config,
                          const TrainerOptions& options) {
  const TrainConfig& tc = config.base;
  const torch::Device device(options.device);
  torch::nn::Module& module = task.module();
  module.to(device);
  const int64_t n = task.num_train_samples();
  if (n <= 0) throw Error("train: the training set is empty (no samples to train on)");
  const int64_t batch = std::min(tc.batch_size, n);
  TrainSummary summary;
  summary.steps_per_epoch = std::max<int64_t>(1, n / batch);
  summary.total_steps = tc.epochs > 0 ? tc.epochs * summary.steps_per_epoch : tc.steps;
  const int64_t spe = summary.steps_per_epoch;
  const int64_t total = summary.total_steps;

  std::vector<double> base_lrs;
  torch::optim::AdamW optimizer(optimizer_groups(task, tc, base_lrs),
                                torch::optim::AdamWOptions(tc.lr).weight_decay(tc.weight_decay));
  torch::manual_seed(tc.seed);
  LoopState state;
  const std::string last_path = run_file(options.run_dir, kRunLastCheckpoint);
  const std::string best_path = run_file(options.run_dir, kRunBestCheckpoint);
  if (options.resume) resume_from(last_path, device, module, optimizer, state);
  MetricsLog log(run_file(options.run_dir, kRunMetricsFile), options.resume ? state.step : -1);

  Progress progress("train", total, "step", options.progress);
  progress.start_at(state.step);
  const auto session_start = std::chrono::steady_clock::now();
  auto interval_start = session_start;
  const double elapsed_before = state.elapsed_s;
  auto elapsed_now = [&] {
    return elapsed_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - session_start).count();
  };
  torch::Tensor permutation;
  int64_t permutation_epoch = -1;
  double grad_norm = 0.0;

  while (state.step < total) {
    const int64_t epoch = state.step / spe;
    const int64_t position = state.step % spe;
    if (permutation_epoch != epoch) {
      permutation = epoch_permutation(tc.seed, epoch, n);
      permutation_epoch = epoch;
    }
    const torch::Tensor indices = permutation.slice(0, position * batch, (position + 1) * batch);
    const double lr = learning_rate(config, state.step, total);
    set_learning_rates(optimizer, base_lrs, lr / tc.lr);
    const double loss_value =
        optimizer_step(task, optimizer, tc, indices, device, state, epoch, last_path, grad_norm);
    state.add_step(loss_value, task.last_loss_parts());
    const int64_t epoch_number = (state.step - 1) / spe + 1;

    if (state.step % tc.log_every == 0 || state.step == total) {
      const auto now = std::chrono::steady_clock::now();
      const double interval_s = std::chrono::duration<double>(now - interval_start).count();
      interval_start = now;
      log.append(
          training_line(state, epoch_number, lr, grad_norm, batch, interval_s, elapsed_now()));
    }
    const bool validate_now =
        tc.eval_every > 0 ? state.step % tc.eval_every == 0 : state.step % spe == 0;
    bool saved_last = false;
    if (validate_now || state.step == total) {
      summary.last_validation =
          validate_and_log(task, device, epoch_number, elapsed_now, state, log);
      state.elapsed_s = elapsed_now();
      if (summary.last_validation.score > state.best_score) {
        state.best_score = summary.last_validation.score;
        state.best_step = state.step;
        save_checkpoint(best_path, module, optimizer, state);
      }
      if (config.save_every == 0) {
        save_checkpoint(last_path, module, optimizer, state);
        saved_last = true;
      }
    }
    const bool stop = options.stop_at_step > 0 && state.step >= options.stop_at_step;
    if (!saved_last && (state.step == total || stop ||
                        (config.save_every > 0 && state.step % config.save_every == 0))) {
      state.elapsed_s = elapsed_now();
      save_checkpoint(last_path, module, optimizer, state);
    }
    char note[64];
    std::snprintf(note, sizeof note, "loss %.4f", loss_value);
    progress.update(state.step, note);
    if (stop) break;
  }
  progress.finish();
  summary.steps = state.step;
  summary.best_score = state.best_score;
  summary.best_step = state.best_step;
  summary.finished = state.step >= total;
  summary.train_time_s = state.elapsed_s;
  return summary;
}

}  // namespace craft
