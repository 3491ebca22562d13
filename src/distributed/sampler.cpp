#include "distributed/sampler.h"

#include <torch/torch.h>

#include "core/error.h"

namespace craft::distributed {

int64_t samples_per_rank(int64_t n, int world_size) {
  return (n + world_size - 1) / world_size;
}

torch::Tensor rank_shard(const torch::Tensor& permutation, int rank, int world_size) {
  CRAFT_DEMAND(world_size >= 1 && rank >= 0 && rank < world_size, "rank_shard: bad rank");
  const int64_t n = permutation.size(0);
  CRAFT_DEMAND(n > 0, "rank_shard: empty permutation");
  if (world_size == 1) return permutation;
  const int64_t total = samples_per_rank(n, world_size) * world_size;
  torch::Tensor padded = permutation;
  // As DistributedSampler: repeat the head, the whole list as often as the padding needs.
  while (padded.size(0) < total) {
    padded = torch::cat({padded, permutation.slice(0, 0, total - padded.size(0))});
  }
  return padded.slice(0, rank, total, world_size);
}

}  // namespace craft::distributed
