#pragma once
// Training checkpoints (train/trainer.h writes them: {"model", "optimizer", "rng_state",
// "meta"}): what inference and warm starts read of them, the model part, checked shape by
// shape against the module the config builds.

#include <torch/nn/module.h>
#include <torch/serialize/input-archive.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "models/parameter_report.h"

namespace craft::models {

/// Opens a checkpoint onto `device`, after checking every entry against its CRC-32. Error
/// naming `path` when it is missing, unreadable, truncated or corrupted.
torch::serialize::InputArchive open_checkpoint(const std::string& path,
                                               const torch::Device& device);

/// Loads the archive's "model" part into `module`. Error naming `path` and the first tensor
/// whose shape differs from the module's (a checkpoint of another model config).
void load_model_part(torch::serialize::InputArchive& archive, torch::nn::Module& module,
                     const std::string& path);

/// Loads the model part of a checkpoint into `module`, checking every parameter's and
/// buffer's shape. Returns the checkpoint's step.
int64_t load_checkpoint_weights(torch::nn::Module& module, const std::string& path);

/// What load_matching_checkpoint_weights took from a checkpoint; tensor names as
/// named_parameters() / named_buffers() spell them.
struct PartialLoadReport {
  int64_t step = 0;  ///< the checkpoint's step
  std::vector<std::string> loaded;
  /// Longer along the first dimension than in the checkpoint, the rest the same: the leading
  /// rows are copied, the new ones (appended tokens) keep their fresh initialisation.
  std::vector<std::string> grown;
  /// In the module but absent from the checkpoint, or of another shape there: these keep
  /// their fresh initialisation.
  std::vector<std::string> fresh;
  std::vector<std::string> unused;  ///< in the checkpoint, not in the module
};

/// Warm start across model configs (a model that adds an input, or drops one): copies each
/// checkpoint tensor whose name and shape match the module's, and the leading rows of one
/// that grew along its first dimension; leaves the rest as they are.
PartialLoadReport load_matching_checkpoint_weights(torch::nn::Module& module,
                                                   const std::string& path);

/// Trainable parameter count.
int64_t count_parameters(const torch::nn::Module& module);
/// The trainable counts, in total and per child module.
ParameterReport parameter_report(const torch::nn::Module& module);

}  // namespace craft::models
