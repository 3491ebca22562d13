#pragma once
// Which process of a data-parallel run this is, as a launcher describes it in the
// environment: torchrun (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT), Slurm
// (SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID) or Open MPI (OMPI_COMM_WORLD_*). No torch here.

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace craft::distributed {

inline constexpr int kDefaultMasterPort = 29500;  ///< torchrun's

struct WorldSpec {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;  ///< the rank on this machine (picks the GPU)
  std::string master_addr = "127.0.0.1";
  int master_port = kDefaultMasterPort;
  std::string launcher;  ///< "torchrun", "slurm", "mpi" or "craft --nproc"
  /// Rank 0 serves the rendezvous store; false under torchrun, whose agent serves it
  /// (TORCHELASTIC_USE_AGENT_STORE), every rank then a client under `store_prefix`.
  bool serve_store = true;
  std::string store_prefix;
};

/// Reads a variable: nullptr when unset. The default reads the process environment.
using EnvLookup = std::function<const char*(const char*)>;

/// The world the environment describes, or nullopt when no launcher's variables are set.
/// RANK/WORLD_SIZE win over Open MPI's, which win over Slurm's. Error naming the variable
/// when one is malformed, out of range or missing (MASTER_ADDR for a world of several
/// machines' ranks is required unless the launcher runs everything on this machine).
std::optional<WorldSpec> world_from_environment(const EnvLookup& lookup = {});

/// The environment variables a worker of `world` needs (torchrun's names).
std::vector<std::pair<std::string, std::string>> world_environment(const WorldSpec& world);

/// A TCP port free on this machine's loopback now (the kernel's pick).
int free_local_port();

}  // namespace craft::distributed
