#pragma once
// A data-parallel process group on c10d: a TCPStore rendezvous at the master's address, and
// ProcessGroupGloo on CPU (ProcessGroupNCCL on CUDA when libtorch has it). Every failure of
// the rendezvous or of a collective is an Error naming this rank, within the timeout: a rank
// that died or never joined ends every process instead of hanging them.

#include <torch/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "distributed/world.h"

namespace craft::distributed {

/// A collective in flight (DistributedGroup::allreduce_sum_async).
class PendingReduce {
 public:
  struct Impl;
  explicit PendingReduce(std::shared_ptr<Impl> impl);
  /// Waits for the result; Error naming the rank and `what_` on failure or timeout.
  void wait();

 private:
  std::shared_ptr<Impl> impl_;
};

class DistributedGroup {
 public:
  /// Joins `world`: rank 0 serves the store, the others connect; every rank then waits for
  /// all the others. Error after `timeout_s`, naming the ranks that never joined (rank 0) or
  /// the address that never answered (the others).
  DistributedGroup(const WorldSpec& world, double timeout_s);
  ~DistributedGroup();
  DistributedGroup(const DistributedGroup&) = delete;
  DistributedGroup& operator=(const DistributedGroup&) = delete;

  /// The tensor backend for `device`: Gloo for "cpu", NCCL for "cuda". Every rank calls it
  /// once before the first tensor collective; the store's exchanges work without it.
  void start_backend(const std::string& device);
  /// "gloo" or "nccl", the backend start_backend picks for `device`.
  static std::string backend_for(const std::string& device);

  /// This rank's device: "cuda" becomes "cuda:<local rank>" (one GPU per rank).
  std::string rank_device(const std::string& device) const;

  int rank() const { return world_.rank; }
  int world_size() const { return world_.world_size; }
  /// The started backend's name; "" before start_backend.
  const std::string& backend() const { return backend_; }

  /// Overwrites every tensor with rank 0's, in place. `what` names them in errors.
  void broadcast(const std::vector<torch::Tensor>& tensors, const std::string& what);
  /// Sums `tensor` (contiguous) over the ranks in place, asynchronously.
  PendingReduce allreduce_sum_async(const torch::Tensor& tensor, const std::string& what);
  /// Sums the values over the ranks (every rank gets the sums), in float64.
  std::vector<double> allreduce_sum(const std::vector<double>& values, const std::string& what);
  /// Rank 0's `value` on every rank (others pass anything), through the store.
  std::string broadcast_bytes(const std::string& value, const std::string& what);
  /// Refuses ranks that disagree: compares a hash of `value` across the ranks, and throws
  /// Error on every rank, naming each rank whose hash differs from rank 0's, when they are
  /// not all equal. `what`: "configs", "data", ...
  void require_same(const std::string& what, const std::string& value);
  /// Every rank's `value`, by rank, on every rank, through the store (no backend needed).
  std::vector<std::string> all_gather_bytes(const std::string& value, const std::string& what);

  struct Impl;

 private:
  std::string next_key(const std::string& what);
  void read_by_every_rank(const std::string& key);

  WorldSpec world_;
  double timeout_s_;
  std::string backend_;
  std::string device_ = "cpu";  ///< where the backend's tensors live
  int64_t sequence_ = 0;        ///< store keys of collectives made through the store
  std::unique_ptr<Impl> impl_;
};

}  // namespace craft::distributed
