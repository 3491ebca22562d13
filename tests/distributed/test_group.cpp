// The c10d process group and the bucketed gradient average, with two ranks as two threads of
// this process over real TCPStore and Gloo (the CLI tests run them as processes).

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <exception>
#include <functional>
#include <thread>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "core/error.h"
#include "distributed/grad_sync.h"
#include "distributed/group.h"
#include "distributed/world.h"
#include "test_util.h"

namespace craft {
namespace {

distributed::WorldSpec rank_of_two(int rank, int port) {
  distributed::WorldSpec world;
  world.rank = rank;
  world.world_size = 2;
  world.local_rank = rank;
  world.master_port = port;
  world.launcher = "test";
  return world;
}

// Runs `body(group)` as ranks 0 and 1 at once; rethrows the first rank's error. With
// `agent_store` a TCPStore server stands in for torchrun's agent, and both ranks are clients.
void as_two_ranks(const std::function<void(distributed::DistributedGroup&)>& body,
                  double timeout_s = 30.0, bool agent_store = false) {
  const int port = distributed::free_local_port();
  c10::intrusive_ptr<c10d::TCPStore> agent;
  if (agent_store) {
    c10d::TCPStoreOptions options;
    options.port = static_cast<uint16_t>(port);
    options.isServer = true;
    options.waitWorkers = false;
    agent = c10::make_intrusive<c10d::TCPStore>("127.0.0.1", options);
  }
  std::exception_ptr errors[2];
  auto run = [&](int rank) {
    try {
      distributed::WorldSpec world = rank_of_two(rank, port);
      if (agent_store) {
        world.serve_store = false;
        world.store_prefix = "/worker/attempt_0";
      }
      distributed::DistributedGroup group(world, timeout_s);
      group.start_backend("cpu");
      body(group);
    } catch (...) {
      errors[rank] = std::current_exception();
    }
  };
  std::thread other(run, 1);
  run(0);
  other.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

TEST(Group, CollectivesAgree) {
  as_two_ranks([](distributed::DistributedGroup& group) {
    EXPECT_EQ(group.backend(), "gloo");
    const double r = group.rank();
    const std::vector<double> sums = group.allreduce_sum({r, 10.0 * (r + 1)}, "test values");
    EXPECT_EQ(sums, (std::vector<double>{1.0, 30.0}));
    torch::Tensor t = torch::full({3}, r + 5.0);
    group.broadcast({t}, "a test tensor");
    EXPECT_TRUE(torch::equal(t, torch::full({3}, 5.0)));
    EXPECT_EQ(group.broadcast_bytes(group.rank() == 0 ? "from zero" : "", "text"), "from zero");
    group.require_same("configs", "same");
  });
}

TEST(Group, JoinsAStoreTorchrunsAgentServes) {
  as_two_ranks(
      [](distributed::DistributedGroup& group) {
        EXPECT_EQ(group.allreduce_sum({1.0}, "test values"), (std::vector<double>{2.0}));
        EXPECT_EQ(group.broadcast_bytes(group.rank() == 0 ? "agent" : "", "text"), "agent");
      },
      30.0, /*agent_store=*/true);
}

TEST(Group, DifferentConfigsAreRefusedOnEveryRank) {
  int refused = 0;
  try {
    as_two_ranks([&](distributed::DistributedGroup& group) {
      try {
        group.require_same("configs", group.rank() == 0 ? "lr 1e-3" : "lr 1e-2");
      } catch (const Error& e) {
        ++refused;
        EXPECT_NE(std::string(e.what()).find("different configs"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("rank 1 has hash"), std::string::npos);
        throw;
      }
    });
  } catch (const Error&) {
  }
  EXPECT_EQ(refused, 2);
}

TEST(Group, ARankThatNeverJoinsIsNamed) {
  const int port = distributed::free_local_port();
  const auto start = std::chrono::steady_clock::now();
  test::expect_error([&] { distributed::DistributedGroup group(rank_of_two(0, port), 1.0); },
                     {"rank 0 of 2", "did not complete within", "rank(s) 1 never joined"});
  test::expect_error(
      [&] {
        distributed::DistributedGroup group(rank_of_two(1, distributed::free_local_port()), 1.0);
      },
      {"rank 1 of 2", "did not answer", "MASTER_ADDR"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
}

// Two ranks' averaged gradient equals the gradient of their samples together: the buckets
// (tiny, so that there are several) overlap backward and come back in place.
TEST(GradientSync, AveragesAcrossRanksInBuckets) {
  torch::manual_seed(3);
  const torch::Tensor x = torch::randn({8, 5});
  const torch::Tensor y = torch::randn({8, 2});
  auto make_net = [] {
    torch::manual_seed(11);
    return torch::nn::Sequential(torch::nn::Linear(5, 7), torch::nn::Tanh(),
                                 torch::nn::Linear(7, 2));
  };
  auto whole = make_net();
  torch::mse_loss(whole->forward(x), y).backward();
  std::vector<torch::Tensor> expected;
  for (const auto& p : whole->parameters()) expected.push_back(p.grad().clone());

  std::vector<torch::Tensor> got[2];
  int64_t buckets = 0;
  // Made here: the ranks' threads share the global generator.
  torch::nn::Sequential nets[2] = {make_net(), make_net()};
  as_two_ranks([&](distributed::DistributedGroup& group) {
    auto& net = nets[group.rank()];
    distributed::GradientSync sync(group, net->parameters(),
                                   50.0 / (1024 * 1024));  // ~50 B buckets
    const int r = group.rank();
    for (int step = 0; step < 2; ++step) {  // the second step reuses the buckets
      sync.begin();
      const auto rows = torch::arange(r * 4, r * 4 + 4);
      torch::mse_loss(net->forward(x.index({rows})), y.index({rows})).backward();
      sync.finish();
    }
    for (const auto& p : net->parameters()) got[r].push_back(p.grad().clone());
    if (r == 0) buckets = sync.num_buckets();
  });
  EXPECT_GE(buckets, 3);
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(torch::allclose(got[0][i], expected[i], 1e-6, 1e-7)) << "parameter " << i;
    EXPECT_TRUE(torch::equal(got[0][i], got[1][i])) << "parameter " << i;
  }
}

// A parameter that only one rank's graph reaches gets the same gradient on both (the mean,
// the other's share zero), so that the ranks' parameters stay equal.
TEST(GradientSync, AParameterOneRankDoesNotReachStaysInStep) {
  torch::Tensor got[2];
  bool defined[2] = {false, false};
  torch::nn::Linear shareds[2] = {torch::nn::Linear(3, 2), torch::nn::Linear(3, 2)};
  torch::nn::Linear branches[2] = {torch::nn::Linear(3, 2), torch::nn::Linear(3, 2)};
  as_two_ranks([&](distributed::DistributedGroup& group) {
    torch::nn::Linear& shared = shareds[group.rank()];
    torch::nn::Linear& branch = branches[group.rank()];
    std::vector<torch::Tensor> parameters = shared->parameters();
    for (const auto& p : branch->parameters()) parameters.push_back(p);
    distributed::GradientSync sync(group, parameters);
    sync.begin();
    const torch::Tensor x = torch::ones({4, 3});
    torch::Tensor loss = shared(x).sum();
    if (group.rank() == 0) loss = loss + branch(x).sum();
    loss.backward();
    sync.finish();
    const int r = group.rank();
    defined[r] = branch->weight.grad().defined();
    if (defined[r]) got[r] = branch->weight.grad().clone();
  });
  ASSERT_TRUE(defined[0] && defined[1]);
  EXPECT_TRUE(torch::equal(got[0], got[1]));
  EXPECT_TRUE(torch::allclose(got[0], torch::full({2, 3}, 2.0)));  // 4 rows / 2 ranks
}

}  // namespace
}  // namespace craft
