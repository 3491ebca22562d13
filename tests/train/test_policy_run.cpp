// The policy training run (train/policy_run.h): run folder, checkpoints with statistics,
// resume, init from another run (whole or partial), and z from a trained estimator.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/fs.h"
#include "datasets/episode.h"
#include "datasets/policy_dataset.h"
#include "estimator_fixtures.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "policy_fixtures.h"
#include "test_util.h"
#include "train/estimator_run.h"
#include "train/policy_run.h"
#include "train/run_folder.h"
#include "train/split.h"
#include "train/trainer.h"

namespace craft {
namespace {

using namespace policy_fixtures;

/// The options of a run from `data` into `out`, without a progress bar.
train::TrainRunOptions quiet_run(const std::string& data, const std::string& out) {
  train::TrainRunOptions options;
  options.data_dir = data;
  options.out_dir = out;
  options.progress = false;
  return options;
}

TEST(PolicyRun, TrainsSavesStatsAndResumes) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  write_mixed_synthetic_episodes(data, 16, 20);
  Json config = {{"kind", "policy"},
                 {"model", models::to_json(tiny_model(true))},
                 {"policy", {{"n_action_steps", 1}, {"temporal_ensemble", true}}},
                 {"data", policy::to_json(tiny_data())},
                 {"train",
                  {{"steps", 12},
                   {"batch_size", 4},
                   {"lr", 1e-3},
                   {"log_every", 4},
                   {"eval_every", 6},
                   {"seed", 3u}}},
                 {"compute", {{"threads", 1}, {"device", "cpu"}}}};
  const test::TempDir out_scratch("policy-data");
  const std::string out = out_scratch.file("run");
  train::TrainRunOptions options = quiet_run(data, out);
  options.stop_at_step = 6;
  train::PolicyRunResult run = train::train_policy_run(config, "test", options);
  EXPECT_EQ(run.run.status, train::RunStatus::kStopped);
  for (const char* f : {"config.json", "run.json", "split.json", "stats.json", "metrics.jsonl",
                        "last.pt", "best.pt"}) {
    EXPECT_TRUE(path_exists(run_file(out, f))) << f;
  }
  // The first validation is the best so far: best.pt is last.pt's file, not a second write.
  EXPECT_TRUE(std::filesystem::equivalent(run_file(out, "best.pt"), run_file(out, "last.pt")));
  options.resume = true;
  options.stop_at_step = 0;
  run = train::train_policy_run(Json(), "test", options);
  EXPECT_EQ(run.run.status, train::RunStatus::kFinished);
  EXPECT_EQ(run.run.training.steps, 12);
  // run.json is the result's one mapping.
  EXPECT_EQ(load_json_file(run_file(out, "run.json")), train::to_json(run));
  EXPECT_EQ(train::to_json(run).at("status"), "finished");
  const auto metrics = train::read_metrics(run_file(out, "metrics.jsonl"));
  bool saw_val = false;
  int train_lines = 0;
  const double kl_weight = tiny_model(true).kl_weight;
  for (const auto& m : metrics) {
    saw_val |= m.contains("val_l1") && m.contains("val_kl");
    if (m.contains("val_loss")) continue;
    ++train_lines;
    ASSERT_TRUE(m.contains("l1") && m.contains("kl")) << m.dump();
    EXPECT_NEAR(m.at("loss").get<double>(),
                m.at("l1").get<double>() + kl_weight * m.at("kl").get<double>(), 1e-4)
        << m.dump();
  }
  EXPECT_TRUE(saw_val);
  EXPECT_EQ(train_lines, 3);

  // The checkpoint carries the statistics: a fresh policy loading best.pt gets them.
  const policy::NormStats saved =
      policy::norm_stats_from_json(load_json_file(run_file(out, "stats.json")), "stats.json");
  policy::ActPolicy pol(tiny_model(true), {});
  models::load_checkpoint_weights(*pol.module(), run_file(out, "best.pt"));
  EXPECT_NEAR(pol.stats().action.mean[4], saved.action.mean[4], 1e-6);
  EXPECT_NEAR(pol.stats().sa.std[1], saved.sa.std[1], 1e-5);
}

TEST(PolicyRun, LeavesTheSaTokensToTheDataAndRecordsTheCount) {
  const test::TempDir data_scratch("policy-data");
  write_mixed_synthetic_episodes(data_scratch.path(), 12, 5);
  const test::TempDir out_scratch("policy-run");
  models::ActOptions model = tiny_model(true);
  model.sa_sensors = models::kSaSensorsFromData;
  EXPECT_THROW(policy::ActPolicy(model, {}), Error);  // a network needs the count
  // Per sensor, the paper's skin makes 2 SA images; pooled, 1.
  for (const auto& [pooling, images] : {std::pair<std::string, int64_t>{"per_sensor", 2},
                                        std::pair<std::string, int64_t>{"pooled", 1}}) {
    Json config = tiny_run_config(model, 1, 1e-3, 3);
    config["data"]["tactile"]["sensors"] = pooling;
    const std::string out = out_scratch.file(pooling);
    train::train_policy_run(config, "test", quiet_run(data_scratch.path(), out));
    const Json saved = load_json_file(run_file(out, "config.json"));
    EXPECT_EQ(saved.at("model").at("sa_sensors"), images) << pooling;
    // The run's checkpoint loads into the recorded model.
    policy::ActPolicy pol(
        models::act_options_from_json(JsonFields(saved.at("model"), "model", "config.json")), {});
    models::load_checkpoint_weights(*pol.module(), run_file(out, "last.pt"));
  }
  // A one-pad skin of field vectors (the left pad's magnitudes along z) makes one image.
  const test::TempDir one_pad("policy-one-pad");
  for (const auto& file : datasets::list_episode_files(data_scratch.path())) {
    Episode ep = datasets::read_episode(file);
    const int64_t n = ep.tactile.dim(0), taxels = ep.tactile.dim(2);
    NdArray<float> vectors({n, 1, taxels, 3});
    for (int64_t i = 0; i < n * taxels; ++i) {
      vectors.data[static_cast<size_t>(3 * i + 2)] =
          ep.tactile.data[static_cast<size_t>((i / taxels) * 2 * taxels + i % taxels)];
    }
    ep.tactile = vectors;
    ep.tactile_names = {"left"};
    datasets::write_episode(one_pad.file(std::filesystem::path(file).filename().string()), ep);
  }
  const std::string one_pad_run = out_scratch.file("one_pad");
  train::train_policy_run(tiny_run_config(model, 1, 1e-3, 3), "test",
                          quiet_run(one_pad.path(), one_pad_run));
  EXPECT_EQ(load_json_file(run_file(one_pad_run, "config.json")).at("model").at("sa_sensors"), 1);

  // A dataset without tactile data has nothing to count.
  const test::TempDir bare("policy-bare");
  Episode ep = datasets::read_episode(datasets::list_episode_files(data_scratch.path()).front());
  ep.tactile = {};
  ep.tactile_t.clear();
  ep.tactile_layout_mm = {};
  ep.tactile_rate_hz = 0.0;
  datasets::write_episode(bare.file("episode_000000.hdf5"), ep);
  try {
    train::train_policy_run(tiny_run_config(model, 1, 1e-3, 3), "test",
                            quiet_run(bare.path(), out_scratch.file("bare")));
    ADD_FAILURE() << "a dataset without tactile data was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected tactile data (model.sa_sensors -1"),
              std::string::npos)
        << e.what();
  }
}

TEST(PolicyRun, InitFineTunesFromAnotherRunWithItsOwnStatistics) {
  auto write_data = [](const test::TempDir& dir, float action_offset) {
    for (int i = 0; i < 5; ++i) {
      Episode ep = synthetic_episode(16, 40 + i, i % 2 ? "sufficient" : "insufficient");
      for (auto& v : ep.action.data) v += action_offset;
      datasets::write_episode(dir.file("ep" + std::to_string(i) + ".hdf5"), ep);
    }
    return dir.path();
  };
  const test::TempDir data_a_scratch("policy-data"), data_b_scratch("policy-data");
  const std::string data_a = write_data(data_a_scratch, 0.0f);
  const std::string data_b = write_data(data_b_scratch, 5.0f);
  auto config = [](int64_t steps, double lr) {
    Json c = tiny_run_config(tiny_model(true), steps, lr, 5u);
    c["model"].erase("lr_backbone");
    return c;
  };
  const test::TempDir root_scratch("policy-data");
  const std::string& root = root_scratch.path();
  train::TrainRunOptions a = quiet_run(data_a, root + "/a");
  train::train_policy_run(config(6, 1e-3), "test", a);

  // One step at a vanishing learning rate: B's weights are A's, its statistics its own data's.
  train::TrainRunOptions b = a;
  b.data_dir = data_b;
  b.out_dir = root + "/b";
  Json frozen = config(1, 1e-12);
  frozen["model"]["lr_backbone"] = 1e-12;
  frozen["init"]["from"] = a.out_dir;
  const train::PolicyRunResult run = train::train_policy_run(frozen, "test", b);
  ASSERT_TRUE(run.init.has_value());
  EXPECT_EQ(run.init->checkpoint, run_file(a.out_dir, "last.pt"));
  EXPECT_EQ(run.init->step, 6);
  EXPECT_FALSE(run.init->partial);
  policy::ActPolicy pol_a(tiny_model(true), {});
  policy::ActPolicy pol_b(tiny_model(true), {});
  policy::ActPolicy fresh(tiny_model(true), {});
  models::load_checkpoint_weights(*pol_a.module(), run_file(a.out_dir, "last.pt"));
  models::load_checkpoint_weights(*pol_b.module(), run_file(b.out_dir, "last.pt"));
  const auto named_a = pol_a.module()->model->named_parameters();
  const auto named_b = pol_b.module()->model->named_parameters();
  const auto named_fresh = fresh.module()->model->named_parameters();
  ASSERT_EQ(named_a.size(), named_b.size());
  for (const auto& item : named_a) {
    const torch::Tensor& wb = named_b[item.key()];
    EXPECT_LT((item.value() - wb).abs().max().item<double>(), 1e-6) << item.key();
  }
  // A's training moved its weights away from a fresh initialisation, so the match above is
  // A's, not the seed's.
  EXPECT_GT((named_a["action_head.weight"] - named_fresh["action_head.weight"])
                .abs()
                .max()
                .item<double>(),
            1e-4);
  const policy::NormStats stats_b =
      policy::norm_stats_from_json(load_json_file(run_file(b.out_dir, "stats.json")), "stats.json");
  EXPECT_NEAR(stats_b.action.mean[0], pol_a.stats().action.mean[0] + 5.0, 0.05);
  EXPECT_NEAR(pol_b.stats().action.mean[0], stats_b.action.mean[0], 1e-6);

  train::TrainRunOptions missing = b;
  missing.out_dir = root + "/missing";
  Json from_empty = config(1, 1e-3);
  from_empty["init"]["from"] = root + "/empty_run";
  std::filesystem::create_directory(root + "/empty_run");
  // A missing init checkpoint.
  test::expect_error([&] { train::train_policy_run(from_empty, "test", missing); },
                     {root + "/empty_run/last.pt: expected a checkpoint"});
  EXPECT_FALSE(path_exists(missing.out_dir));
  Json wider = config(1, 1e-3);
  wider["model"]["d_model"] = 64;
  wider["model"]["dim_feedforward"] = 128;
  wider["init"]["from"] = a.out_dir;
  train::TrainRunOptions mismatch = b;
  mismatch.out_dir = root + "/mismatch";
  // A checkpoint of another model size.
  test::expect_error([&] { train::train_policy_run(wider, "test", mismatch); },
                     {"a/last.pt: tensor 'model.action_head.weight': expected shape [14, 64] "
                      "(from the config), found [14, 32]"});
  // A resume continues from the run's own last.pt: the CLI refuses --init beside --resume.
  write_json_atomic(root + "/c.json", config(1, 1e-3));
  const auto resumed = test::run_craft("-q train --config " + root + "/c.json --out " + b.out_dir +
                                       " --resume --init " + a.out_dir);
  EXPECT_EQ(resumed.exit_code, 2) << resumed.err;
  EXPECT_NE(resumed.err.find("--init: cannot be combined with --resume"), std::string::npos)
      << resumed.err;
}

torch::Tensor additional_positions(policy::ActPolicy& policy) {
  return policy.module()->named_parameters()["model.additional_pos_embed.weight"];
}

// data.affordance_from "estimator": the run trains on what a real estimator run confirms over
// its episodes, with the filter the bundle will have, and says so in run.json.
TEST(PolicyRun, TrainsOnTheEstimatorsFilteredAffordance) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  write_mixed_synthetic_episodes(data, 64, 80);
  const test::TempDir root_scratch("policy-data");
  const std::string& root = root_scratch.path();
  Json estimator_config = Json::parse(test::tiny_estimator_config("cwt_cnn"));
  estimator_config["train"]["epochs"] = 2;
  // make_episode's thirds: its no-contact third ends inside the input history.
  estimator_config["data"]["classes"] = {"success", "failure"};
  train::TrainRunOptions e = quiet_run(data, root + "/estimator");
  train::train_estimator_run(estimator_config, "test", e);

  Json config = tiny_run_config(tiny_model(true), 2, 1e-3, 7u);
  config["data"]["affordance_from"] = "estimator";
  config["data"]["estimator"] = e.out_dir;
  config["data"]["estimator_online"] = {{"duration_ms", 200.0}};
  train::TrainRunOptions options = quiet_run(data, root + "/policy");
  const train::PolicyRunResult run = train::train_policy_run(config, "test", options);
  ASSERT_TRUE(run.affordance.has_value());
  const train::PolicyAffordanceRecord& z = *run.affordance;
  EXPECT_EQ(train::to_json(run).at("affordance").at("from"), "estimator");
  EXPECT_EQ(z.estimator, e.out_dir);
  EXPECT_EQ(z.filter.at("duration_ms"), 200.0);
  EXPECT_EQ(z.filter.at("ema_alpha"), 0.5);  // the estimator run's own

  const train::EpisodeSplit split = train::read_split(run_file(options.out_dir, "split.json"));
  std::vector<std::string> train_paths;
  for (const auto& name : split.train) train_paths.push_back(data + "/" + name);
  const train::EstimatedAffordance expected =
      train::estimate_affordance_states(e.out_dir, train_paths, {{"duration_ms", 200.0}}, false);
  EXPECT_DOUBLE_EQ(z.label_agreement_train, expected.label_agreement);
  const Json saved = load_json_file(run_file(options.out_dir, "config.json"));
  EXPECT_EQ(saved.at("data").at("estimator_online").at("duration_ms"), 200.0);

  // A missing estimator run fails before any training, naming the folder.
  config["data"]["estimator"] = root + "/no_such_run";
  options.out_dir = root + "/policy2";
  test::expect_error([&] { train::train_policy_run(config, "test", options); },
                     {root + "/no_such_run"});

  // An estimator checkpoint shares no tensor with a policy: --init-partial refuses it rather
  // than train from a fresh start that the run would report as a warm one.
  Json plain = tiny_run_config(tiny_model(true), 1, 1e-3, 7u);
  plain["init"] = {{"from", e.out_dir}, {"partial", true}};
  train::TrainRunOptions from_estimator = options;
  from_estimator.out_dir = root + "/policy3";
  test::expect_error([&] { train::train_policy_run(plain, "test", from_estimator); },
                     {run_file(e.out_dir, "last.pt"), "found none of"});
  // Refused before the run folder is made and the data loads.
  EXPECT_FALSE(path_exists(from_estimator.out_dir));
}

TEST(PolicyRun, PartialInitCopiesTheMatchingTensorsAndListsTheRest) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  write_mixed_synthetic_episodes(data, 16, 60);
  auto config = [](const models::ActOptions& model, int64_t steps, double lr) {
    return tiny_run_config(model, steps, lr, 7u);
  };
  models::ActOptions sa_only = tiny_model(true);
  sa_only.affordance_token = false;
  const models::ActOptions sa_ra = tiny_model(true);
  const test::TempDir root_scratch("policy-data");
  const std::string& root = root_scratch.path();
  train::TrainRunOptions a = quiet_run(data, root + "/sa");
  train::train_policy_run(config(sa_only, 4, 1e-3), "test", a);

  // CACT(SA) -> CACT(SA+RA): one step at a vanishing learning rate keeps the copied weights.
  train::TrainRunOptions b = a;
  b.out_dir = root + "/sa_ra";
  Json warm = config(sa_ra, 1, 1e-12);
  warm["init"] = {{"from", a.out_dir}, {"partial", true}};
  const train::PolicyRunResult run = train::train_policy_run(warm, "test", b);
  ASSERT_TRUE(run.init.has_value());
  const train::PolicyInitRecord& init = *run.init;
  EXPECT_TRUE(init.partial);
  EXPECT_EQ(init.step, 4);
  EXPECT_EQ(init.fresh, (std::vector<std::string>{"model.affordance_proj.bias",
                                                  "model.affordance_proj.weight"}));
  EXPECT_TRUE(init.unused.empty()) << train::to_json(init).dump();
  EXPECT_EQ(init.grown, (std::vector<std::string>{"model.additional_pos_embed.weight"}));
  // The record reads back from run.json as it was written (a resume carries it over).
  const Json saved = load_json_file(run_file(b.out_dir, "run.json")).at("init_from");
  EXPECT_EQ(train::to_json(train::policy_init_record_from_json(saved, "run.json")), saved);
  policy::ActPolicy pol_a(sa_only, {});
  policy::ActPolicy pol_b(sa_ra, {});
  models::load_checkpoint_weights(*pol_a.module(), run_file(a.out_dir, "last.pt"));
  models::load_checkpoint_weights(*pol_b.module(), run_file(b.out_dir, "last.pt"));
  auto named_b = pol_b.module()->named_parameters();
  int64_t compared = 0;
  for (const auto& item : pol_a.module()->named_parameters()) {
    const torch::Tensor* wb = named_b.find(item.key());
    ASSERT_NE(wb, nullptr) << item.key();
    if (wb->sizes() != item.value().sizes()) continue;
    EXPECT_LT((item.value() - *wb).abs().max().item<double>(), 1e-6) << item.key();
    ++compared;
  }
  EXPECT_GT(compared, 20);
  const size_t state_size =
      pol_b.module()->named_parameters().size() + pol_b.module()->named_buffers().size();
  EXPECT_EQ(static_cast<size_t>(init.loaded) + init.grown.size() + init.fresh.size(), state_size);
  // The latent and proprio tokens keep their learned positions; the appended affordance
  // token's row is new.
  const torch::Tensor pos_a = additional_positions(pol_a);
  const torch::Tensor pos_b = additional_positions(pol_b);
  ASSERT_EQ(pos_b.size(0), pos_a.size(0) + 1);
  EXPECT_LT((pos_b.narrow(0, 0, pos_a.size(0)) - pos_a).abs().max().item<double>(), 1e-6);

  // CACT(SA+RA) -> ACT: the tactile encoder is left over, the proprio projection changes shape.
  train::TrainRunOptions c = b;
  c.out_dir = root + "/act";
  Json act_config = config(tiny_model(false), 1, 1e-12);
  act_config["init"] = {{"from", b.out_dir}, {"partial", true}};
  const train::PolicyRunResult act_run = train::train_policy_run(act_config, "test", c);
  ASSERT_TRUE(act_run.init.has_value());
  const auto& unused = act_run.init->unused;
  EXPECT_NE(std::find(unused.begin(), unused.end(), "model.affordance_proj.weight"), unused.end());
  EXPECT_TRUE(std::any_of(unused.begin(), unused.end(), [](const std::string& name) {
    return name.rfind("model.sa_backbone.", 0) == 0;
  }));
  const auto& act_fresh = act_run.init->fresh;
  EXPECT_NE(std::find(act_fresh.begin(), act_fresh.end(), "model.input_proj_robot_state.weight"),
            act_fresh.end());

  train::TrainRunOptions without_init = a;
  without_init.out_dir = root + "/no_init";
  Json partial_alone = config(sa_ra, 1, 1e-3);
  partial_alone["init"]["partial"] = true;
  test::expect_error([&] { train::train_policy_run(partial_alone, "test", without_init); },
                     {"test: init.partial: expected init.from"});
  EXPECT_FALSE(path_exists(without_init.out_dir));
}

}  // namespace
}  // namespace craft
