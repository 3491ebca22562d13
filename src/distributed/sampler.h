#pragma once
// Each rank's share of an epoch, as torch.utils.data.DistributedSampler draws it: the epoch's
// permutation (the same on every rank) padded by its own head to a multiple of the world
// size, then every world_size-th index from the rank's own. Every rank gets the same count.

#include <torch/types.h>

#include <cstdint>

namespace craft::distributed {

/// ceil(n / world_size): each rank's samples per epoch.
int64_t samples_per_rank(int64_t n, int world_size);

/// The indices of `permutation` [n] (int64) that `rank` trains on this epoch,
/// [samples_per_rank(n, world_size)].
torch::Tensor rank_shard(const torch::Tensor& permutation, int rank, int world_size);

}  // namespace craft::distributed
