// The world a launcher describes (torchrun, Slurm, Open MPI), the epoch shards
// (DistributedSampler's rule) and the local worker launcher, on real processes.

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include "core/error.h"
#include "distributed/launcher.h"
#include "distributed/sampler.h"
#include "distributed/world.h"
#include "test_util.h"

namespace craft {
namespace {

distributed::EnvLookup env_of(const std::map<std::string, std::string>& vars) {
  return [vars](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(World, NoLauncherIsNoWorld) {
  EXPECT_FALSE(distributed::world_from_environment(env_of({{"HOME", "/root"}})).has_value());
}

TEST(World, TorchrunVariables) {
  const auto world = distributed::world_from_environment(env_of({{"RANK", "3"},
                                                                 {"WORLD_SIZE", "4"},
                                                                 {"LOCAL_RANK", "1"},
                                                                 {"MASTER_ADDR", "node7"},
                                                                 {"MASTER_PORT", "29611"}}));
  ASSERT_TRUE(world.has_value());
  EXPECT_EQ(world->rank, 3);
  EXPECT_EQ(world->world_size, 4);
  EXPECT_EQ(world->local_rank, 1);
  EXPECT_EQ(world->master_addr, "node7");
  EXPECT_EQ(world->master_port, 29611);
  EXPECT_EQ(world->launcher, "torchrun");
}

TEST(World, SlurmAndMpiVariables) {
  const auto slurm = distributed::world_from_environment(env_of({{"SLURM_PROCID", "5"},
                                                                 {"SLURM_NTASKS", "8"},
                                                                 {"SLURM_LOCALID", "1"},
                                                                 {"MASTER_ADDR", "10.0.0.2"}}));
  ASSERT_TRUE(slurm.has_value());
  EXPECT_EQ(slurm->rank, 5);
  EXPECT_EQ(slurm->world_size, 8);
  EXPECT_EQ(slurm->local_rank, 1);
  EXPECT_EQ(slurm->master_port, distributed::kDefaultMasterPort);
  EXPECT_EQ(slurm->launcher, "slurm");
  const auto mpi = distributed::world_from_environment(
      env_of({{"OMPI_COMM_WORLD_RANK", "1"}, {"OMPI_COMM_WORLD_SIZE", "2"}}));
  ASSERT_TRUE(mpi.has_value());
  EXPECT_EQ(mpi->rank, 1);
  EXPECT_EQ(mpi->launcher, "mpi");
  // A single-task Slurm job (an array task of a sweep) is a world of one.
  const auto alone =
      distributed::world_from_environment(env_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "1"}}));
  ASSERT_TRUE(alone.has_value());
  EXPECT_EQ(alone->world_size, 1);
}

TEST(World, TorchrunsAgentServesTheStore) {
  const auto world =
      distributed::world_from_environment(env_of({{"RANK", "0"},
                                                  {"WORLD_SIZE", "2"},
                                                  {"TORCHELASTIC_USE_AGENT_STORE", "True"},
                                                  {"TORCHELASTIC_RESTART_COUNT", "3"}}));
  ASSERT_TRUE(world.has_value());
  EXPECT_FALSE(world->serve_store);
  EXPECT_EQ(world->store_prefix, "/worker/attempt_3");
  EXPECT_TRUE(distributed::world_from_environment(env_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}}))
                  ->serve_store);
}

TEST(World, MalformedVariablesAreNamed) {
  test::expect_error(
      [] {
        distributed::world_from_environment(env_of({{"RANK", "x"}, {"WORLD_SIZE", "2"}}));
      },
      {"RANK", "expected an integer in [0, 1]", "'x'"});
  test::expect_error(
      [] {
        distributed::world_from_environment(env_of({{"RANK", "2"}, {"WORLD_SIZE", "2"}}));
      },
      {"RANK", "'2'"});
  test::expect_error(
      [] {
        distributed::world_from_environment(env_of({{"RANK", "0"}}));
      },
      {"WORLD_SIZE", "unset"});
  test::expect_error(
      [] {
        distributed::world_from_environment(
            env_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "70000"}}));
      },
      {"MASTER_PORT", "'70000'"});
  test::expect_error(
      [] {
        distributed::world_from_environment(env_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}));
      },
      {"MASTER_ADDR", "scontrol show hostnames"});
}

TEST(Sampler, ShardsAsDistributedSampler) {
  // torch.utils.data.DistributedSampler(shuffle, drop_last=False): pad with the head, then
  // rank r takes r, r + W, ... of the padded list.
  const torch::Tensor perm = torch::tensor({4, 0, 3, 1, 2}, torch::kLong);
  EXPECT_TRUE(
      torch::equal(distributed::rank_shard(perm, 0, 2), torch::tensor({4, 3, 2}, torch::kLong)));
  EXPECT_TRUE(
      torch::equal(distributed::rank_shard(perm, 1, 2), torch::tensor({0, 1, 4}, torch::kLong)));
  // Padding longer than the list repeats it whole.
  const torch::Tensor two = torch::tensor({1, 0}, torch::kLong);
  EXPECT_TRUE(torch::equal(distributed::rank_shard(two, 4, 5), torch::tensor({1}, torch::kLong)));
  EXPECT_TRUE(torch::equal(distributed::rank_shard(two, 2, 5), torch::tensor({1}, torch::kLong)));
  EXPECT_EQ(distributed::samples_per_rank(5, 2), 3);
  EXPECT_TRUE(torch::equal(distributed::rank_shard(perm, 0, 1), perm));
}

TEST(Launcher, AFailedRankEndsTheOthersAfterTheGrace) {
  distributed::LocalLaunch launch;
  launch.nproc = 2;
  launch.grace_s = 1.0;
  // Rank 1 fails at once; rank 0 would run for a minute.
  launch.argv = {"/bin/sh", "-c", "[ \"$RANK\" = 1 ] && exit 7; exec sleep 60"};
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(distributed::launch_local_workers(launch), 7);
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(took_s, 15.0);
}

// A job scheduler that cancels the launcher (SIGTERM) ends its workers too.
TEST(Launcher, PassesASignalToTheWorkers) {
  distributed::LocalLaunch launch;
  launch.nproc = 2;
  launch.grace_s = 30.0;
  launch.argv = {"/bin/sh", "-c", "exec sleep 60"};
  std::thread cancel([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::kill(::getpid(), SIGTERM);
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(distributed::launch_local_workers(launch), 128 + SIGTERM);
  cancel.join();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 15.0);
}

TEST(Launcher, WorkersSeeTheirWorld) {
  ::unsetenv("CRAFT_NUM_THREADS");
  test::TempDir dir("launcher");
  distributed::LocalLaunch launch;
  launch.nproc = 2;
  launch.threads_per_worker = 1;
  launch.argv = {"/bin/sh", "-c",
                 "echo \"$RANK $WORLD_SIZE $LOCAL_RANK $MASTER_ADDR $CRAFT_NUM_THREADS\" > " +
                     dir.path() + "/rank$RANK"};
  ASSERT_EQ(distributed::launch_local_workers(launch), 0);
  EXPECT_EQ(test::run_command("cat " + dir.path() + "/rank1").out, "1 2 1 127.0.0.1 1\n");
  EXPECT_EQ(test::run_command("cat " + dir.path() + "/rank0").out, "0 2 0 127.0.0.1 1\n");
}

}  // namespace
}  // namespace craft
