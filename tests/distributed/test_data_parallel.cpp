// craft train data-parallel, end to end with real processes over Gloo on this machine: the
// 2-rank run against the 1-rank run of twice the batch, --nproc 1 against the plain run,
// resume across world sizes, both kinds of run, and the failures (a killed rank, a rank that
// never joins, ranks with different configs or data) ending every process with an error
// naming it.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "core/fs.h"
#include "distributed/world.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator_fixtures.h"
#include "models/checkpoint.h"
#include "policy_fixtures.h"
#include "test_util.h"
#include "train/run_folder.h"

namespace craft {
namespace {

using TensorMap = std::map<std::string, torch::Tensor>;

// An estimator run's parameters and buffers from its last.pt.
TensorMap run_weights(const std::string& run) {
  const estimator::EstimatorConfig c = estimator::estimator_config_from_json(
      load_json_file(run + "/config.json"), run + "/config.json");
  const auto shape =
      load_json_file(run + "/run.json").at("sample_shape").get<std::vector<int64_t>>();
  estimator::EstimatorNet net = estimator::make_estimator_net(c.model, shape);
  models::load_checkpoint_weights(*net.module, run + "/last.pt");
  TensorMap out;
  for (const auto& p : net.module->named_parameters()) out[p.key()] = p.value().clone();
  for (const auto& b : net.module->named_buffers()) out[b.key()] = b.value().clone();
  return out;
}

double max_abs_difference(const TensorMap& a, const TensorMap& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (const auto& [name, t] : a) {
    const auto it = b.find(name);
    if (it == b.end()) {
      ADD_FAILURE() << name << " missing";
      continue;
    }
    if (!t.is_floating_point()) continue;
    worst = std::max(worst, (t - it->second).abs().max().item<double>());
  }
  return worst;
}

// The environment of rank `rank` of a torchrun-style world of two at `port`.
std::string rank_env(int rank, int port) {
  return "RANK=" + std::to_string(rank) + " WORLD_SIZE=2 LOCAL_RANK=" + std::to_string(rank) +
         " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " ";
}

class DataParallel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::TempDir("data-parallel");
    root_ = scratch_->path();
    test::write_synthetic_dataset(root_ + "/data", 6);
    write_file_atomic(root_ + "/seq_mlp.json", test::tiny_estimator_config("seq_mlp"));
    write_file_atomic(root_ + "/cwt_cnn.json", test::tiny_estimator_config("cwt_cnn"));
  }
  static void TearDownTestSuite() {
    delete scratch_;
    scratch_ = nullptr;
  }
  // craft -q train with the seq-MLP config, `extra` appended.
  static test::CommandResult train(const std::string& prefix, const std::string& run,
                                   const std::string& extra) {
    return test::run_command(prefix + CRAFT_CLI_PATH + " -q train --config " + root_ +
                             "/seq_mlp.json --data " + root_ + "/data --out " + root_ + "/" + run +
                             " " + extra);
  }
  static test::TempDir* scratch_;
  static std::string root_;
};
test::TempDir* DataParallel::scratch_ = nullptr;
std::string DataParallel::root_;

// The target: k steps of 2 ranks x batch b reach the parameters of 1 rank x batch 2b.
TEST_F(DataParallel, TwoRanksMatchOneRankOfTwiceTheBatch) {
  const std::string steps = "--set train.epochs=0 train.steps=6 train.eval_every=6 ";
  const auto one = train("", "one", steps + "train.batch_size=16");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto two = train("", "two", steps + "train.batch_size=8 --nproc 2");
  ASSERT_EQ(two.exit_code, 0) << two.err;
  const double difference =
      max_abs_difference(run_weights(root_ + "/one"), run_weights(root_ + "/two"));
  std::printf("max |2 ranks x 8 - 1 rank x 16| over the parameters: %.3g\n", difference);
  EXPECT_LT(difference, 1e-5);
  const Json run = load_json_file(root_ + "/two/run.json");
  EXPECT_EQ(run.at("world_size"), 2);
  EXPECT_EQ(run.at("backend"), "gloo");
  EXPECT_EQ(run.at("batch_per_rank"), 8);
  EXPECT_EQ(run.at("effective_batch"), 16);
  EXPECT_TRUE(run.contains("allreduce_wait_ms_per_step"));
  EXPECT_EQ(load_json_file(root_ + "/one/run.json").at("world_size"), 1);
  // Rank 0 alone wrote the folder: one summary line on stdout, one metrics line per step.
  EXPECT_EQ(std::count(two.out.begin(), two.out.end(), '\n'), 1) << two.out;
  EXPECT_NE(two.out.find("world size 2"), std::string::npos) << two.out;
  EXPECT_EQ(train::read_metrics(root_ + "/two/metrics.jsonl").size(),
            train::read_metrics(root_ + "/one/metrics.jsonl").size());
}

TEST_F(DataParallel, OneProcessIsThePlainRun) {
  const std::string steps = "--set train.epochs=0 train.steps=4 ";
  ASSERT_EQ(train("", "plain", steps).exit_code, 0);
  const auto nproc1 = train("", "nproc1", steps + "--nproc 1");
  ASSERT_EQ(nproc1.exit_code, 0) << nproc1.err;
  EXPECT_EQ(max_abs_difference(run_weights(root_ + "/plain"), run_weights(root_ + "/nproc1")), 0.0);
}

TEST_F(DataParallel, ResumesAcrossWorldSizes) {
  const std::string steps = "--set train.epochs=0 train.steps=8 train.eval_every=4 ";
  ASSERT_EQ(train("", "grow", steps + "--stop-after 3").exit_code, 0);
  const auto grown = train("", "grow", steps + "--resume --nproc 2");
  ASSERT_EQ(grown.exit_code, 0) << grown.err;
  const auto two = train("", "shrink", steps + "--stop-after 3 --nproc 2");
  ASSERT_EQ(two.exit_code, 0) << two.err;
  const auto shrunk = train("", "shrink", steps + "--resume");
  ASSERT_EQ(shrunk.exit_code, 0) << shrunk.err;
  for (const char* run : {"grow", "shrink"}) {
    const Json info = load_json_file(root_ + "/" + run + "/run.json");
    EXPECT_EQ(info.at("status"), "finished") << run;
    EXPECT_EQ(info.at("steps"), 8) << run;
    int64_t last = 0;
    for (const Json& line : train::read_metrics(root_ + "/" + run + "/metrics.jsonl")) {
      EXPECT_GE(line.at("step").get<int64_t>(), last) << run;
      last = line.at("step").get<int64_t>();
    }
    EXPECT_EQ(last, 8) << run;
  }
  EXPECT_EQ(load_json_file(root_ + "/grow/run.json").at("world_size"), 2);
  EXPECT_EQ(load_json_file(root_ + "/shrink/run.json").at("world_size"), 1);
  // An epoch-counted run's steps mean another point of the data on another world size.
  ASSERT_EQ(train("", "epochs", "--stop-after 2").exit_code, 0);
  const auto refused = train("", "epochs", "--resume --nproc 2");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("resume it on 1 process(es), or give the run train.steps"),
            std::string::npos)
      << refused.err;
  EXPECT_EQ(train("", "epochs", "--resume").exit_code, 0);
}

// The second target: the 2-process CWT+CNN learns as the 1-process one.
TEST_F(DataParallel, TwoProcessEstimatorLearnsAsOne) {
  auto accuracy = [&](const std::string& run, const std::string& extra) {
    const auto r = test::run_command(std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ +
                                     "/cwt_cnn.json --data " + root_ + "/data --out " + root_ +
                                     "/" + run + " " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return load_json_file(root_ + "/" + run + "/run.json")
        .at("last_validation")
        .at("metrics")
        .at("accuracy")
        .get<double>();
  };
  const double one = accuracy("cnn1", "");
  const double two = accuracy("cnn2", "--nproc 2 --set train.batch_size=8");
  std::printf("validation accuracy: 1 process %.4f, 2 processes %.4f\n", one, two);
  EXPECT_GT(one, 0.8);
  EXPECT_NEAR(two, one, 0.01);
}

TEST_F(DataParallel, PolicyRunsOnTwoRanks) {
  const std::string data = root_ + "/policy-data";
  make_dirs(data);
  policy_fixtures::write_mixed_synthetic_episodes(data, 30, 4);
  const Json config =
      policy_fixtures::tiny_run_config(policy_fixtures::tiny_model(true), 4, 1e-3, 2);
  write_json_atomic(root_ + "/policy.json", config);
  const auto r = test::run_command(std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ +
                                   "/policy.json --data " + data + " --out " + root_ +
                                   "/policy --nproc 2 --set train.batch_size=2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json run = load_json_file(root_ + "/policy/run.json");
  EXPECT_EQ(run.at("world_size"), 2);
  EXPECT_EQ(run.at("effective_batch"), 4);
  EXPECT_EQ(run.at("status"), "finished");
  EXPECT_TRUE(path_exists(root_ + "/policy/stats.json"));
}

// A rank killed mid-run ends the other within the timeout, with an error naming the rank:
// under --nproc the launcher names the dead one; under a torchrun-style launch the survivor
// names itself and the failed collective.
TEST_F(DataParallel, AKilledRankEndsTheRun) {
  const std::string long_run = "--set train.epochs=0 train.steps=1000000 train.log_every=1 ";
  const std::string out = root_ + "/killed";
  const std::string script =
      std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ + "/seq_mlp.json --data " +
      root_ + "/data --out " + out + " " + long_run + "--nproc 2 --dist-timeout 20 > " + out +
      ".log 2>&1 & launcher=$!\n"
      "for i in $(seq 1200); do [ -s " +
      out +
      "/metrics.jsonl ] && break; sleep 0.1; done\n"
      "for d in /proc/[0-9]*; do\n"
      "  grep -qx \"PPid:\t$launcher\" $d/status 2>/dev/null || continue\n"
      "  tr '\\0' '\\n' < $d/environ | grep -qx RANK=1 && kill -9 ${d#/proc/}\n"
      "done\n"
      "wait $launcher; echo \"exit $?\"\n";
  const auto start = std::chrono::steady_clock::now();
  const auto r = test::run_command("timeout 200 sh -c '" + script + "'");
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(r.out.find("exit 1"), std::string::npos) << r.out << r.err;
  const std::string log = read_file(out + ".log");
  EXPECT_NE(log.find("rank 1 of 2 was killed by signal 9"), std::string::npos) << log;
  EXPECT_LT(took_s, 120.0);

  const int port = distributed::free_local_port();
  const std::string env_out = root_ + "/killed-env";
  const std::string args = std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ +
                           "/seq_mlp.json --data " + root_ + "/data --out " + env_out + " " +
                           long_run + "--dist-timeout 20";
  const std::string env_script = rank_env(0, port) + args + " > " + env_out +
                                 ".log0 2>&1 & r0=$!\n" + rank_env(1, port) + args +
                                 " > /dev/null 2>&1 & r1=$!\n"
                                 "for i in $(seq 1200); do [ -s " +
                                 env_out +
                                 "/metrics.jsonl ] && break; sleep 0.1; done\n"
                                 "kill -9 $r1; wait $r0; echo \"exit $?\"\n";
  const auto env_run = test::run_command("timeout 200 sh -c '" + env_script + "'");
  EXPECT_NE(env_run.out.find("exit 1"), std::string::npos) << env_run.out << env_run.err;
  const std::string log0 = read_file(env_out + ".log0");
  EXPECT_NE(log0.find("rank 0 of 2"), std::string::npos) << log0;
  EXPECT_NE(log0.find("failed"), std::string::npos) << log0;
}

TEST_F(DataParallel, ARankThatNeverJoinsEndsTheRun) {
  const auto start = std::chrono::steady_clock::now();
  const auto r = train(rank_env(0, distributed::free_local_port()), "alone", "--dist-timeout 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("rank(s) 1 never joined"), std::string::npos) << r.err;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);
}

TEST_F(DataParallel, RanksWithDifferentConfigsAreRefused) {
  const int port = distributed::free_local_port();
  const std::string args = std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ +
                           "/seq_mlp.json --data " + root_ + "/data --out " + root_ +
                           "/mismatch --dist-timeout 30 --set train.lr=";
  const auto r = test::run_command(
      "(" + rank_env(0, port) + args + "0.001 2> " + root_ + "/mismatch.err0; echo \"r0 $?\") & (" +
      rank_env(1, port) + args + "0.002 2> " + root_ + "/mismatch.err1; echo \"r1 $?\") & wait");
  EXPECT_NE(r.out.find("r0 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("r1 1"), std::string::npos) << r.out;
  for (const char* f : {"/mismatch.err0", "/mismatch.err1"}) {
    const std::string err = read_file(root_ + f);
    EXPECT_NE(err.find("different configs"), std::string::npos) << err;
    EXPECT_NE(err.find("rank 1 has hash"), std::string::npos) << err;
  }
}

TEST_F(DataParallel, RanksWithDifferentDataAreRefused) {
  test::write_synthetic_dataset(root_ + "/data-short", 5);  // 10 episodes against 12
  const int port = distributed::free_local_port();
  const std::string args = std::string(CRAFT_CLI_PATH) + " -q train --config " + root_ +
                           "/seq_mlp.json --out " + root_ +
                           "/data-mismatch --dist-timeout 30 --data ";
  const auto r =
      test::run_command("(" + rank_env(0, port) + args + root_ + "/data 2> " + root_ +
                        "/data-mismatch.err0; echo \"r0 $?\") & (" + rank_env(1, port) + args +
                        root_ + "/data-short 2> /dev/null; echo \"r1 $?\") & wait");
  EXPECT_NE(r.out.find("r0 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("r1 1"), std::string::npos) << r.out;
  const std::string err = read_file(root_ + "/data-mismatch.err0");
  EXPECT_NE(err.find("different data (episode names and sizes)"), std::string::npos) << err;
}

TEST_F(DataParallel, NprocUnderALauncherIsAUsageError) {
  const auto r = train(rank_env(0, 1), "nested", "--nproc 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--nproc: expected no launcher"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace craft
