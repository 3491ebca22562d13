#pragma once
// Named-tensor files: a pickled dict {name: tensor} that Python's torch.load reads as a plain
// dict, and that torch.save({...}) files (two keys or more, pytorch/pytorch#67902) load from.
// Used for checkpoints, weight exports to the Python references and converted weights.

#include <torch/nn/module.h>

#include <map>
#include <string>
#include <vector>

namespace craft::models {

using NamedTensors = std::map<std::string, torch::Tensor>;

/// Every parameter and buffer of `module` by its dotted name, detached, on the CPU.
NamedTensors module_state(const torch::nn::Module& module);

/// Copies `tensors` into `module`'s parameters and buffers by name. Every parameter and
/// buffer must be present with the same shape; names in `tensors` that the module lacks are
/// an error unless listed under `ignore_prefixes`. `source` names the file in messages.
void load_module_state(torch::nn::Module& module, const NamedTensors& tensors,
                       const std::string& source,
                       const std::vector<std::string>& ignore_prefixes = {});

/// Each tensor's shape by name, as a bundle's manifest lists them.
std::map<std::string, std::vector<int64_t>> tensor_shapes(const NamedTensors& tensors);

/// Writes atomically, tensors moved to the CPU.
void save_named_tensors(const std::string& path, const NamedTensors& tensors);

/// Reads a file written by save_named_tensors or Python's torch.save of a str -> tensor dict.
/// Error names the file when it is missing or holds anything else.
NamedTensors load_named_tensors(const std::string& path);

}  // namespace craft::models
