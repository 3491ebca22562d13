#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "core/fs.h"
#include "core/interrupt.h"
#include "core/ndarray.h"
#include "core/progress.h"
#include "distributed/grad_sync.h"
#include "distributed/group.h"
#include "distributed/sampler.h"
#include "train/run_folder.h"

namespace craft::train {

namespace {

// A fresh generator per epoch: shuffling needs no saved state, so a resume mid-epoch sees
// the same order as an uninterrupted run.
torch::Tensor epoch_permutation(uint64_t seed, int64_t epoch, int64_t n) {
  const uint64_t mixed = seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(epoch) + 1;
  auto generator = at::detail::createCPUGenerator(mixed);
  return torch::randperm(n, generator, torch::TensorOptions().dtype(torch::kLong));
}

// Rank 0 keeps the run's seed (a 1-process world trains as a plain run); the others get
// their own stream, so that dropout and the CVAE's noise differ between shards.
uint64_t rank_seed(uint64_t seed, int rank) {
  return rank == 0 ? seed : seed ^ (0xD1B54A32D192ED03ULL * static_cast<uint64_t>(rank));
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
  /// The world the steps were counted in (absent before data-parallel runs: 1 and unknown).
  int world_size = 1;
  int64_t steps_per_epoch = 0;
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
    v("world_size", world_size);
    v("steps_per_epoch", steps_per_epoch);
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
  // up, which ends the process. write_file_atomic reports it and keeps the previous file. The
  // buffer is sized for the weights and AdamW's two moments up front: grown as it fills, a
  // policy's 300 MB would be copied over and over.
  std::string bytes;
  size_t weight_bytes = 0;
  for (const torch::Tensor& t : module.parameters()) weight_bytes += t.nbytes();
  for (const torch::Tensor& t : module.buffers()) weight_bytes += t.nbytes();
  bytes.reserve(3 * weight_bytes + (size_t{1} << 20));
  archive.save_to([&bytes](const void* data, size_t size) {
    bytes.append(static_cast<const char*>(data), size);
    return size;
  });
  write_file_atomic(path, bytes);
}

/// The saves after a validation: last.pt when save_every leaves it to the validations, and
/// best.pt when this one is the best so far, as a link to last.pt when both hold this state (a
/// CPU size policy's pair of checkpoints is over 600 MB). Returns whether last.pt was saved.
bool save_after_validation(bool best, bool save_last, const std::string& last_path,
                           const std::string& best_path,
                           const std::function<void(const std::string&)>& save, bool writer) {
  if (save_last) save(last_path);
  if (best && save_last && writer) link_file_atomic(last_path, best_path);
  if (best && !save_last) save(best_path);
  return save_last;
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
/// In a data-parallel run rank 0 reads the file and sends its bytes to the others, which may
/// not see the run folder. Only rank 0 restores its generator; the others reseed theirs from
/// `seed`, their rank and the step.
void resume_from(const std::string& last_path, const torch::Device& device, uint64_t seed,
                 distributed::DistributedGroup* group, torch::nn::Module& module,
                 torch::optim::Optimizer& optimizer, LoopState& state) {
  const bool first = group == nullptr || group->rank() == 0;
  torch::serialize::InputArchive archive;
  if (first) archive = models::open_checkpoint(last_path, device);
  if (group != nullptr) {
    const std::string bytes = group->broadcast_bytes(first ? read_file(last_path) : "", "last.pt");
    if (!first) archive.load_from(bytes.data(), bytes.size(), device);
  }
  models::load_model_part(archive, module, last_path);
  torch::serialize::InputArchive optimizer_archive;
  archive.read("optimizer", optimizer_archive);
  optimizer.load(optimizer_archive);
  c10::IValue meta;
  archive.read("meta", meta);
  state = loop_state_from_json(Json::parse(meta.toStringRef()));
  if (!first) {
    torch::manual_seed(rank_seed(seed + static_cast<uint64_t>(state.step), group->rank()));
    return;
  }
  torch::Tensor rng;
  archive.read("rng_state", rng);
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(rng.to(torch::kCPU));
}

/// What one optimizer step measured.
struct StepResult {
  double loss = 0.0;
  double grad_norm = 0.0;
  double allreduce_wait_s = 0.0;
};

/// One optimizer step on a batch. Data-parallel (`sync`): the gradients are averaged across
/// ranks before clipping. Error (naming the step and `last_path`, which keeps the last good
/// save) when the loss or the gradient norm is not finite.
StepResult optimizer_step(TrainTask& task, torch::optim::Optimizer& optimizer,
                          const TrainConfig& tc, const torch::Tensor& indices,
                          const torch::Device& device, distributed::GradientSync* sync,
                          const LoopState& state, int64_t epoch, const std::string& last_path) {
  torch::nn::Module& module = task.module();
  module.train();
  if (sync != nullptr) {
    sync->begin();
  } else {
    optimizer.zero_grad();
  }
  torch::Tensor loss = task.train_loss(indices, device);
  StepResult result;
  result.loss = loss.item<double>();
  if (!std::isfinite(result.loss)) {
    throw Error("train: the loss became non-finite (" + std::to_string(result.loss) + ") at step " +
                std::to_string(state.step + 1) + " (epoch " + std::to_string(epoch + 1) +
                "); training stopped. " + last_path +
                " keeps the last good save; lower train.lr or check the data for NaN/Inf");
  }
  loss.backward();
  if (sync != nullptr) result.allreduce_wait_s = sync->finish();
  std::vector<torch::Tensor> parameters = module.parameters();
  const double clip =
      tc.grad_clip_norm > 0 ? tc.grad_clip_norm : std::numeric_limits<double>::infinity();
  result.grad_norm = torch::nn::utils::clip_grad_norm_(parameters, clip);
  if (!std::isfinite(result.grad_norm)) {
    throw Error("train: the gradient norm became non-finite at step " +
                std::to_string(state.step + 1) + "; training stopped. " + last_path +
                " keeps the last good save; lower train.lr");
  }
  optimizer.step();
  return result;
}

/// The mean over the ranks of each value, in place (alone: unchanged).
void average_over_ranks(distributed::DistributedGroup* group, const std::vector<double*>& values,
                        const std::string& what) {
  if (group == nullptr || values.empty()) return;
  std::vector<double> local;
  for (const double* v : values) local.push_back(*v);
  const std::vector<double> sums = group->allreduce_sum(local, what);
  for (size_t i = 0; i < values.size(); ++i) {
    *values[i] = sums[i] / static_cast<double>(group->world_size());
  }
}

/// Scales every group's base learning rate by the schedule's factor.
void set_learning_rates(torch::optim::Optimizer& optimizer, const std::vector<double>& base_lrs,
                        double scale) {
  for (size_t g = 0; g < optimizer.param_groups().size(); ++g) {
    static_cast<torch::optim::AdamWOptions&>(optimizer.param_groups()[g].options())
        .lr(base_lrs[g] * scale);
  }
}

/// A validation pass, logged by rank 0 (`log` null on the others); the running training
/// loss of the line restarts. Every rank validates rank 0's model: its buffers (BatchNorm
/// statistics) are sent first.
Validation validate_and_log(TrainTask& task, const torch::Device& device, int64_t epoch_number,
                            const std::function<double()>& elapsed_s,
                            distributed::DistributedGroup* group, LoopState& state,
                            MetricsLog* log) {
  if (group != nullptr) group->broadcast(task.module().buffers(), "the buffers");
  average_over_ranks(group, {&state.val_loss_sum}, "the training loss");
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
  if (log != nullptr) log->append(record);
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

int64_t batch_per_rank(int64_t batch_size, int64_t num_samples, int world_size) {
  return std::min(batch_size, distributed::samples_per_rank(num_samples, world_size));
}

void record_data_parallel(const distributed::DistributedGroup* group, int64_t batch_size,
                          RunRecord& record) {
  record.world_size = group != nullptr ? group->world_size() : 1;
  record.backend =
      group != nullptr ? distributed::DistributedGroup::backend_for(record.device) : "none";
  record.batch_per_rank = batch_per_rank(batch_size, record.num_train, record.world_size);
  record.effective_batch = record.batch_per_rank * record.world_size;
}

namespace {

/// Logs the training line at a logging step (every rank takes part: the losses are averaged
/// over the ranks); rank 0 writes it.
void log_training(distributed::DistributedGroup* group, LoopState& state, int64_t epoch_number,
                  double lr, double grad_norm, int64_t samples_per_step, double interval_s,
                  double elapsed_s, MetricsLog* log) {
  std::vector<double*> sums{&state.log_loss_sum};
  for (auto& entry : state.log_part_sums) sums.push_back(&entry.second);
  average_over_ranks(group, sums, "the training losses");
  Json line =
      training_line(state, epoch_number, lr, grad_norm, samples_per_step, interval_s, elapsed_s);
  if (log != nullptr) log->append(line);
}

/// Records the session's world in `state`. An epoch-counted run (train.epochs) counts its
/// steps in the effective batch of its world: resumed on another world size, a step would mean
/// another point of the schedule and of the data, so that is refused. A train.steps run
/// resumes on any world size.
void adopt_world(bool resumed, const TrainConfig& tc, int64_t spe, int world,
                 const std::string& last_path, LoopState& state) {
  if (resumed && tc.epochs > 0 && state.steps_per_epoch != 0 && state.steps_per_epoch != spe) {
    throw Error(last_path + ": this run counts train.epochs in " +
                std::to_string(state.steps_per_epoch) + " steps per epoch (world size " +
                std::to_string(state.world_size) + "), found " + std::to_string(spe) +
                " on world size " + std::to_string(world) + ": resume it on " +
                std::to_string(state.world_size) + " process(es), or give the run train.steps");
  }
  state.world_size = world;
  state.steps_per_epoch = spe;
}

/// How far the session got, into `summary` (whose totals and all-reduce time are set).
void end_summary(const LoopState& state, int64_t first_step, TrainSummary& summary) {
  summary.steps = state.step;
  summary.session_steps = state.step - first_step;
  summary.best_score = state.best_score;
  summary.best_step = state.best_step;
  summary.finished = state.step >= summary.total_steps;
  summary.train_time_s = state.elapsed_s;
}

/// The stop signal any rank received (core/interrupt.h), so that every rank stops after the
/// same step; 0 while none has.
int stop_signal_everywhere(distributed::DistributedGroup* group) {
  const int local = stop_signal();
  if (group == nullptr || group->world_size() == 1) return local;
  // The sum of the ranks' signals and how many got one: their common signal, where this one
  // has none yet.
  const std::vector<double> sums =
      group->allreduce_sum({static_cast<double>(local), local != 0 ? 1.0 : 0.0}, "the stop signal");
  if (sums[1] == 0.0) return 0;
  return local != 0 ? local : static_cast<int>(std::lround(sums[0] / sums[1]));
}

/// Whether the session ends after `step`: a stop signal (on any rank) or --stop-after.
bool session_ends(const TrainerOptions& options, int64_t step, TrainSummary& summary) {
  summary.interrupted_by = stop_signal_everywhere(options.group);
  return summary.interrupted_by != 0 || (options.stop_at_step > 0 && step >= options.stop_at_step);
}

/// The progress bar's note.
std::string loss_note(double loss) {
  char note[64];
  std::snprintf(note, sizeof note, "loss %.4f", loss);
  return note;
}

/// What a session needs beside the optimizer: in a data-parallel world the gradient sync
/// (after the parameters and buffers are sent from rank 0), and on rank 0 the metrics log.
struct SessionParts {
  std::unique_ptr<distributed::GradientSync> sync;
  std::unique_ptr<MetricsLog> log;
};

SessionParts start_session(const TrainerOptions& options, torch::nn::Module& module,
                           int64_t resumed_step) {
  SessionParts parts;
  distributed::DistributedGroup* group = options.group;
  if (group != nullptr) {
    group->start_backend(options.device);
    group->broadcast(module.parameters(), "the parameters");
    group->broadcast(module.buffers(), "the buffers");
    if (group->world_size() > 1) {
      parts.sync = std::make_unique<distributed::GradientSync>(*group, module.parameters());
    }
  }
  if (group == nullptr || group->rank() == 0) {
    parts.log = std::make_unique<MetricsLog>(run_file(options.run_dir, kRunMetricsFile),
                                             options.resume ? resumed_step : -1);
  }
  return parts;
}

}  // namespace

TrainerOptions trainer_options(const RunStart& start, const TrainRunOptions& options,
                               const std::string& device) {
  TrainerOptions trainer;
  trainer.run_dir = start.dir;
  trainer.resume = options.resume;
  trainer.device = device;
  trainer.progress = options.progress;
  trainer.stop_at_step = options.stop_at_step;
  trainer.group = options.group;
  return trainer;
}

TrainSummary run_training(TrainTask& task, const TrainerConfig& config,
                          const TrainerOptions& options) {
  const TrainConfig& tc = config.base;
  const torch::Device device(options.device);
  torch::nn::Module& module = task.module();
  module.to(device);
  distributed::DistributedGroup* group = options.group;
  const int world = group != nullptr ? group->world_size() : 1;
  const int rank = group != nullptr ? group->rank() : 0;
  const int64_t n = task.num_train_samples();
  if (n <= 0) throw Error("train: the training set is empty (no samples to train on)");
  const int64_t batch = batch_per_rank(tc.batch_size, n, world);
  TrainSummary summary;
  summary.steps_per_epoch = std::max<int64_t>(1, distributed::samples_per_rank(n, world) / batch);
  summary.total_steps = tc.epochs > 0 ? tc.epochs * summary.steps_per_epoch : tc.steps;
  const int64_t spe = summary.steps_per_epoch;
  const int64_t total = summary.total_steps;

  std::vector<double> base_lrs;
  torch::optim::AdamW optimizer(optimizer_groups(task, tc, base_lrs),
                                torch::optim::AdamWOptions(tc.lr).weight_decay(tc.weight_decay));
  torch::manual_seed(rank_seed(tc.seed, rank));
  LoopState state;
  const std::string last_path = run_file(options.run_dir, kRunLastCheckpoint);
  const std::string best_path = run_file(options.run_dir, kRunBestCheckpoint);
  if (options.resume) resume_from(last_path, device, tc.seed, group, module, optimizer, state);
  adopt_world(options.resume, tc, spe, world, last_path, state);
  const SessionParts parts = start_session(options, module, state.step);
  const auto save = [&](const std::string& path) {
    if (rank == 0) save_checkpoint(path, module, optimizer, state);
  };

  Progress progress("train", total, "step", options.progress && rank == 0);
  progress.start_at(state.step);
  const auto session_start = std::chrono::steady_clock::now();
  auto interval_start = session_start;
  const double elapsed_before = state.elapsed_s;
  const int64_t first_step = state.step;
  auto elapsed_now = [&] {
    return elapsed_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - session_start).count();
  };
  torch::Tensor shard;
  int64_t shard_epoch = -1;
  StepResult step;

  while (state.step < total) {
    const int64_t epoch = state.step / spe;
    const int64_t position = state.step % spe;
    if (shard_epoch != epoch) {
      shard = distributed::rank_shard(epoch_permutation(tc.seed, epoch, n), rank, world);
      shard_epoch = epoch;
    }
    const torch::Tensor indices = shard.slice(0, position * batch, (position + 1) * batch);
    const double lr = learning_rate(config, state.step, total);
    set_learning_rates(optimizer, base_lrs, lr / tc.lr);
    step = optimizer_step(task, optimizer, tc, indices, device, parts.sync.get(), state, epoch,
                          last_path);
    summary.allreduce_wait_s += step.allreduce_wait_s;
    state.add_step(step.loss, task.last_loss_parts());
    const int64_t epoch_number = (state.step - 1) / spe + 1;

    if (state.step % tc.log_every == 0 || state.step == total) {
      const auto now = std::chrono::steady_clock::now();
      const double interval_s = std::chrono::duration<double>(now - interval_start).count();
      interval_start = now;
      log_training(group, state, epoch_number, lr, step.grad_norm, batch * world, interval_s,
                   elapsed_now(), parts.log.get());
    }
    const bool validate_now =
        tc.eval_every > 0 ? state.step % tc.eval_every == 0 : state.step % spe == 0;
    bool saved_last = false;
    if (validate_now || state.step == total) {
      summary.last_validation =
          validate_and_log(task, device, epoch_number, elapsed_now, group, state, parts.log.get());
      state.elapsed_s = elapsed_now();
      const bool best = summary.last_validation.score > state.best_score;
      if (best) {
        state.best_score = summary.last_validation.score;
        state.best_step = state.step;
      }
      saved_last = save_after_validation(best, config.save_every == 0, last_path, best_path, save,
                                         rank == 0);
    }
    const bool stop = session_ends(options, state.step, summary);
    if (!saved_last && (state.step == total || stop ||
                        (config.save_every > 0 && state.step % config.save_every == 0))) {
      state.elapsed_s = elapsed_now();
      save(last_path);
    }
    progress.update(state.step, loss_note(step.loss));
    if (stop) break;
  }
  progress.finish();
  end_summary(state, first_step, summary);
  return summary;
}

}  // namespace craft::train
