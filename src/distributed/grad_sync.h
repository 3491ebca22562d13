#pragma once
// The data-parallel gradient average, as PyTorch's DDP does it: the parameters are packed
// into buckets of about `bucket_mb` each, in reverse order (the order backward reaches them);
// a gradient hook copies each gradient into its bucket, and a full bucket's all-reduce starts
// while backward goes on. Buckets start strictly in index order, so every rank issues the
// same collectives in the same order. finish() waits and hands the averages to .grad.
//
// A parameter that gets a gradient on some ranks only (a data-dependent branch) gets the mean
// on every rank, the others' share counted as zero, as DDP's find_unused_parameters does; one
// that gets none anywhere keeps none, as in a single process.

#include <torch/types.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace craft::distributed {

class DistributedGroup;

class GradientSync {
 public:
  /// Registers the hooks on `parameters` (those that require grad).
  GradientSync(DistributedGroup& group, const std::vector<torch::Tensor>& parameters,
               double bucket_mb = 25.0);
  ~GradientSync();
  GradientSync(const GradientSync&) = delete;
  GradientSync& operator=(const GradientSync&) = delete;

  /// Before backward, instead of the optimizer's zero_grad: drops every parameter's .grad
  /// (the last step's views into the buckets).
  void begin();
  /// After backward: starts the buckets backward left, waits for all, and points every
  /// parameter's .grad at its mean over the ranks (a view into its bucket, valid until the
  /// next begin()). Returns the seconds spent waiting (the communication backward did not
  /// hide).
  double finish();
  int64_t num_buckets() const;

  struct State;

 private:
  std::unique_ptr<State> state_;
};

}  // namespace craft::distributed
