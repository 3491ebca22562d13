#include "distributed/world.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/error.h"

namespace craft::distributed {

namespace {

int integer_variable(const EnvLookup& lookup, const char* name, int min, int max) {
  const char* text = lookup(name);
  if (text == nullptr) {
    throw Error(std::string(name) + ": expected an integer in [" + std::to_string(min) + ", " +
                std::to_string(max) + "], found it unset");
  }
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < min || value > max) {
    throw Error(std::string(name) + ": expected an integer in [" + std::to_string(min) + ", " +
                std::to_string(max) + "], found '" + text + "'");
  }
  return static_cast<int>(value);
}

constexpr int kMaxWorld = 1 << 16;

// The variable names of one launcher.
struct LauncherNames {
  const char* launcher;
  const char* rank;
  const char* size;
  const char* local_rank;
};

constexpr LauncherNames kLaunchers[] = {
    {"torchrun", "RANK", "WORLD_SIZE", "LOCAL_RANK"},
    {"mpi", "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_LOCAL_RANK"},
    {"slurm", "SLURM_PROCID", "SLURM_NTASKS", "SLURM_LOCALID"},
};

}  // namespace

std::optional<WorldSpec> world_from_environment(const EnvLookup& given) {
  const EnvLookup lookup = given ? given : [](const char* name) { return std::getenv(name); };
  for (const LauncherNames& names : kLaunchers) {
    if (lookup(names.rank) == nullptr && lookup(names.size) == nullptr) continue;
    WorldSpec world;
    world.launcher = names.launcher;
    world.world_size = integer_variable(lookup, names.size, 1, kMaxWorld);
    world.rank = integer_variable(lookup, names.rank, 0, world.world_size - 1);
    world.local_rank = lookup(names.local_rank) == nullptr
                           ? 0
                           : integer_variable(lookup, names.local_rank, 0, world.world_size - 1);
    if (const char* launched_by = lookup("CRAFT_LAUNCHER")) world.launcher = launched_by;
    const char* addr = lookup("MASTER_ADDR");
    if (addr != nullptr && *addr != '\0') {
      world.master_addr = addr;
    } else if (world.world_size > 1 && world.launcher == "slurm") {
      throw Error("MASTER_ADDR: expected the address of rank 0's machine for a Slurm job of " +
                  std::to_string(world.world_size) +
                  " tasks, found it unset (export MASTER_ADDR=$(scontrol show hostnames "
                  "\"$SLURM_JOB_NODELIST\" | head -n 1))");
    }
    if (lookup("MASTER_PORT") != nullptr) {
      world.master_port = integer_variable(lookup, "MASTER_PORT", 1, 65535);
    }
    // torchrun's agent already serves MASTER_PORT; its workers share the store per restart.
    const char* agent_store = lookup("TORCHELASTIC_USE_AGENT_STORE");
    if (agent_store != nullptr && std::string(agent_store) == "True") {
      world.serve_store = false;
      const char* attempt = lookup("TORCHELASTIC_RESTART_COUNT");
      world.store_prefix = std::string("/worker/attempt_") + (attempt != nullptr ? attempt : "0");
    }
    return world;
  }
  return std::nullopt;
}

std::vector<std::pair<std::string, std::string>> world_environment(const WorldSpec& world) {
  return {{"RANK", std::to_string(world.rank)},
          {"WORLD_SIZE", std::to_string(world.world_size)},
          {"LOCAL_RANK", std::to_string(world.local_rank)},
          {"LOCAL_WORLD_SIZE", std::to_string(world.world_size)},
          {"MASTER_ADDR", world.master_addr},
          {"MASTER_PORT", std::to_string(world.master_port)},
          {"CRAFT_LAUNCHER", world.launcher}};
}

int free_local_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw Error(std::string("free_local_port: socket: ") + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t length = sizeof addr;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) == 0;
  const int error = errno;
  ::close(fd);
  if (!ok) throw Error(std::string("free_local_port: bind: ") + std::strerror(error));
  return ntohs(addr.sin_port);
}

}  // namespace craft::distributed
