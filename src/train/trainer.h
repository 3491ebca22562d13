#pragma once
// The generic optimisation loop every CRAFT model trains with (estimators and policies):
// AdamW, seeded shuffling, gradient clipping, a non-finite-loss stop, metrics.jsonl, a
// progress bar with ETA, validation every epoch (or every eval_every steps), and atomic
// best/last checkpoints carrying model, optimizer, RNG state and step, so that a resumed run
// ends bit-identical to an uninterrupted one on the CPU (same seed and thread count).
//
// A model plugs in by implementing TrainTask: it owns the module and the data and says how
// to compute a batch's loss and how to validate.
//
// Data-parallel (TrainerOptions::group): every rank trains on its shard of each epoch
// (distributed/sampler.h), the gradients are averaged across ranks before clipping
// (distributed/grad_sync.h), every rank validates the same model, and rank 0 alone writes
// metrics.jsonl and the checkpoints and draws the progress bar.

#include <torch/nn/module.h>
#include <torch/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.h"
#include "models/checkpoint.h"
#include "train/run_folder.h"
#include "train/train_config.h"

namespace craft::distributed {
class DistributedGroup;
}  // namespace craft::distributed

namespace craft::train {

/// Parameters that share one base learning rate; the schedule scales every group alike.
struct ParameterGroup {
  std::vector<torch::Tensor> parameters;
  double lr = -1.0;  ///< < 0: train.lr
};

class TrainTask {
 public:
  virtual ~TrainTask() = default;
  /// The module being trained (it moves to the device).
  virtual torch::nn::Module& module() = 0;
  /// The optimizer's groups; every trainable parameter of module() must be in exactly one.
  /// Default: one group at train.lr.
  virtual std::vector<ParameterGroup> parameter_groups();
  /// Named scalar parts of the last train_loss (e.g. {"l1", "kl"}), averaged over each
  /// logging interval into the training lines of metrics.jsonl.
  virtual std::map<std::string, double> last_loss_parts() const { return {}; }
  virtual int64_t num_train_samples() const = 0;
  /// The scalar loss of a batch of training sample indices [B] (int64, CPU), with the module
  /// in train mode, on `device`.
  virtual torch::Tensor train_loss(const torch::Tensor& indices, const torch::Device& device) = 0;
  /// A validation pass (the module is put in eval mode, under no-grad, by the trainer).
  virtual Validation validate(const torch::Device& device) = 0;
};

struct TrainerOptions {
  std::string run_dir;         ///< prepared run folder (train/run_folder.h)
  bool resume = false;         ///< continue from run_dir/last.pt
  std::string device = "cpu";  ///< resolved device ("cpu" or "cuda")
  bool progress = true;        ///< draw the progress bar
  /// Stop (after saving last.pt) once this step is reached; 0 = run to the end. Simulates an
  /// interruption in tests and lets a job array cut a run into time slices.
  int64_t stop_at_step = 0;
  /// The data-parallel world this process is a rank of; nullptr = this process alone.
  distributed::DistributedGroup* group = nullptr;
};

/// The trainer's options for the run that open_run opened as `start` with `options`, on the
/// resolved `device`.
TrainerOptions trainer_options(const RunStart& start, const TrainRunOptions& options,
                               const std::string& device);

/// Each rank's batch: train.batch_size, or its whole epoch share when that is smaller.
int64_t batch_per_rank(int64_t batch_size, int64_t num_samples, int world_size);

/// run.json's data-parallel setup: the world size, the backend (for record.device), the
/// per-rank and the effective batch (of record.num_train samples).
void record_data_parallel(const distributed::DistributedGroup* group, int64_t batch_size,
                          RunRecord& record);

/// Trains `task` under `config`. Error when the loss or gradient turns non-finite (naming
/// the step; last.pt from the previous save is kept) or when a resume checkpoint does not
/// match the module.
TrainSummary run_training(TrainTask& task, const TrainerConfig& config,
                          const TrainerOptions& options);

}  // namespace craft::train
