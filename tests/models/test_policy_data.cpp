// Policy dataset (ACT's chunk padding, statistics, cache) and the policy training run
// (run folder, checkpoints with statistics, resume) on small synthetic episodes.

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
#include "estimator/estimator_run.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "policy/policy_run.h"
#include "test_util.h"
#include "train/estimator_fixtures.h"
#include "train/run_folder.h"
#include "train/split.h"
#include "train/trainer.h"

namespace craft {
namespace {

/// T steps at 50 Hz, 3 cameras 24x32, 14-dim qpos/qvel/action, 1 kHz tactile, labels.
Episode synthetic_episode(int64_t steps, uint64_t seed, const std::string& torque) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Episode ep;
  ep.sim = true;
  ep.torque_condition = torque;
  ep.task = "unscrew";
  ep.tactile_rate_hz = 1000.0;
  ep.qpos = NdArray<float>({steps, 14});
  ep.qvel = NdArray<float>({steps, 14});
  ep.action = NdArray<float>({steps, 14});
  for (int64_t t = 0; t < steps; ++t) {
    for (int64_t j = 0; j < 14; ++j) {
      const float phase = 0.1f * static_cast<float>(t) + 0.3f * static_cast<float>(j);
      ep.qpos.row(t)[j] = std::sin(phase) + 0.01f * normal(rng);
      ep.qvel.row(t)[j] = std::cos(phase);
      ep.action.row(t)[j] = std::sin(phase + 0.1f);
    }
  }
  for (const char* cam : {"global", "left_wrist", "right_wrist"}) {
    NdArray<uint8_t> frames({steps, 24, 32, 3});
    for (auto& v : frames.data) v = static_cast<uint8_t>(rng() % 256);
    ep.images[cam] = frames;
  }
  const int64_t samples = steps * 20;
  ep.tactile = NdArray<float>({samples, 2, 5});
  for (int64_t i = 0; i < samples; ++i) {
    for (int64_t m = 0; m < 10; ++m) {
      ep.tactile.row(i)[m] = 50.0f + (i > samples / 2 ? 30.0f : 0.0f) + 0.5f * normal(rng);
    }
  }
  ep.labels.resize(static_cast<size_t>(steps));
  for (int64_t t = 0; t < steps; ++t) ep.labels[t] = static_cast<uint8_t>(t * 3 / steps);
  return ep;
}

models::ActOptions tiny_model(bool tactile) {
  models::ActOptions o;
  o.cameras = {"global", "left_wrist", "right_wrist"};
  o.image_height = 32;
  o.image_width = 32;
  o.chunk_size = 8;
  o.d_model = 32;
  o.dim_feedforward = 64;
  o.nheads = 2;
  o.enc_layers = 1;
  o.vae_enc_layers = 1;
  o.latent_dim = 4;
  if (tactile) {
    o.qvel_dim = 14;
    o.sa_sensors = 2;
    o.sa_height = 16;
    o.sa_width = 16;
    o.affordance_token = true;
  }
  return o;
}

policy::PolicyDataConfig tiny_data() {
  policy::PolicyDataConfig d;
  d.tactile = {{"sa_height", 16}, {"sa_width", 16}};
  return d;
}

// A run config for the fine-tuning tests: `steps` at `lr` (the backbone's too), evaluated once.
Json tiny_run_config(const models::ActOptions& model, int64_t steps, double lr, uint32_t seed) {
  Json model_json = models::to_json(model);
  model_json["lr_backbone"] = lr;
  return Json{{"kind", "policy"},
              {"model", model_json},
              {"policy", {{"n_action_steps", 1}, {"temporal_ensemble", true}}},
              {"data", policy::to_json(tiny_data())},
              {"train",
               {{"steps", steps},
                {"batch_size", 4},
                {"lr", lr},
                {"log_every", 1},
                {"eval_every", steps},
                {"seed", seed}}},
              {"compute", {{"threads", 1}, {"device", "cpu"}}}};
}

TEST(PolicyDataset, ChunksArePaddedAsAct) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  write_episode(dir + "/ep0.hdf5", synthetic_episode(20, 1, "sufficient"));
  write_episode(dir + "/ep1.hdf5", synthetic_episode(12, 2, "sufficient"));
  const models::ActOptions o = tiny_model(true);
  PolicyDataset data({dir + "/ep0.hdf5", dir + "/ep1.hdf5"}, o, tiny_data());
  ASSERT_EQ(data.num_samples(), 32);
  EXPECT_EQ(data.locate(19), (std::pair<int64_t, int64_t>{0, 19}));
  EXPECT_EQ(data.locate(25), (std::pair<int64_t, int64_t>{1, 5}));
  const policy::NormStats stats = data.compute_stats();
  ASSERT_EQ(stats.sa.size(), 2);
  const models::ActInputs in = data.batch({25, 3}, stats, torch::kCPU);
  // Sample 25 = episode 1 step 5 of 12: 7 valid chunk steps, 1 padded.
  EXPECT_EQ(in.is_pad[0].sum().item<int64_t>(), 1);
  EXPECT_TRUE(in.is_pad[0][7].item<bool>());
  EXPECT_EQ(in.is_pad[1].sum().item<int64_t>(), 0);
  const Episode ep1 = read_episode(dir + "/ep1.hdf5", {false, {}});
  for (int64_t j = 0; j < 8; ++j) {
    // Valid steps are a_{t+j}; the padded one is raw zero, i.e. -mean/std after normalising.
    const float raw = j < 7 ? ep1.action.row(5 + j)[3] : 0.0f;
    const float want = static_cast<float>((raw - stats.action.mean[3]) / stats.action.std[3]);
    EXPECT_NEAR(in.actions[0][j][3].item<float>(), want, 1e-5) << j;
  }
  EXPECT_EQ(in.images.sizes(), (std::vector<int64_t>{2, 3, 3, 32, 32}));
  EXPECT_EQ(in.sa.sizes(), (std::vector<int64_t>{2, 2, 1, 16, 16}));
  EXPECT_EQ(in.affordance[0][ep1.labels[5]].item<float>(), 1.0f);
  EXPECT_NEAR(in.qpos[0][2].item<float>(),
              (ep1.qpos.row(5)[2] - stats.qpos.mean[2]) / stats.qpos.std[2], 1e-5);
}

TEST(PolicyDataset, RelativeChunksAreTargetsMinusTheQueryQpos) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  write_episode(dir + "/ep0.hdf5", synthetic_episode(20, 1, "sufficient"));
  write_episode(dir + "/ep1.hdf5", synthetic_episode(12, 2, "sufficient"));
  const models::ActOptions o = tiny_model(false);
  PolicyDataset data({dir + "/ep0.hdf5", dir + "/ep1.hdf5"}, o, tiny_data(),
                     /*relative_actions=*/true);
  const policy::NormStats stats = data.compute_stats();
  // The statistics run over every valid (t, j) target of every chunk.
  std::vector<double> deltas;
  for (const char* name : {"/ep0.hdf5", "/ep1.hdf5"}) {
    const Episode ep = read_episode(dir + name, {false, {}});
    const int64_t T = ep.num_steps();
    for (int64_t t = 0; t < T; ++t) {
      for (int64_t j = 0; j < std::min<int64_t>(o.chunk_size, T - t); ++j) {
        deltas.push_back(ep.action.row(t + j)[3] - ep.qpos.row(t)[3]);
      }
    }
  }
  double mean = 0, m2 = 0;
  for (double d : deltas) mean += d / static_cast<double>(deltas.size());
  for (double d : deltas) m2 += (d - mean) * (d - mean);
  EXPECT_NEAR(stats.action.mean[3], mean, 1e-6);
  EXPECT_NEAR(stats.action.std[3], std::sqrt(m2 / static_cast<double>(deltas.size() - 1)), 1e-6);

  const models::ActInputs in = data.batch({25}, stats, torch::kCPU);
  const Episode ep1 = read_episode(dir + "/ep1.hdf5", {false, {}});
  for (int64_t j = 0; j < 8; ++j) {
    // Episode 1 step 5 of 12: 7 valid steps; the padded one is a raw zero, as in absolute mode.
    const float raw = j < 7 ? ep1.action.row(5 + j)[3] - ep1.qpos.row(5)[3] : 0.0f;
    const float want = static_cast<float>((raw - stats.action.mean[3]) / stats.action.std[3]);
    EXPECT_NEAR(in.actions[0][j][3].item<float>(), want, 1e-5) << j;
  }
  EXPECT_TRUE(in.is_pad[0][7].item<bool>());
}

TEST(PolicyDataset, ImageCropsMatchThePolicysPreprocessing) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  write_episode(dir + "/ep0.hdf5", synthetic_episode(6, 3, "sufficient"));
  models::ActOptions o = tiny_model(false);
  o.image_crops["left_wrist"] = {0.25, 0.25, 0.75, 0.75};
  PolicyDataset data({dir + "/ep0.hdf5"}, o, tiny_data());
  const models::ActInputs in = data.batch({4}, data.compute_stats(), torch::kCPU);
  const Episode ep = read_episode(dir + "/ep0.hdf5");
  // What the policy makes of step 4's frame at a query.
  const auto query_image = [&](int64_t c, const models::ImageCrop& crop) {
    const NdArray<uint8_t>& frames = ep.images.at(o.cameras[static_cast<size_t>(c)]);
    const torch::Tensor frame =
        torch::from_blob(const_cast<uint8_t*>(frames.row(4)), {24, 32, 3}, torch::kUInt8);
    return policy::preprocess_images(frame, 32, 32, crop);
  };
  for (int64_t c = 0; c < o.num_cameras(); ++c) {
    EXPECT_TRUE(torch::equal(in.images[0][c], query_image(c, o.crop_of(c)))) << c;
  }
  EXPECT_FALSE(torch::equal(in.images[0][1], query_image(1, {})));
}

TEST(PolicyDataset, AffordanceStatesReplaceTheLabels) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  std::vector<std::string> files;
  for (int i = 0; i < 2; ++i) {
    files.push_back(dir + "/ep" + std::to_string(i) + ".hdf5");
    write_episode(files.back(), synthetic_episode(9 + i, 60 + i, "sufficient"));
  }
  PolicyDataset data(files, tiny_model(true), tiny_data());
  const policy::NormStats stats = data.compute_stats();
  std::vector<std::vector<uint8_t>> states = {std::vector<uint8_t>(9), std::vector<uint8_t>(10)};
  for (size_t e = 0; e < states.size(); ++e) {
    for (size_t t = 0; t < states[e].size(); ++t) states[e][t] = static_cast<uint8_t>((t + e) % 3);
  }
  std::vector<int64_t> all(static_cast<size_t>(data.num_samples()));
  std::iota(all.begin(), all.end(), 0);
  const torch::Tensor labelled = data.batch(all, stats).affordance;
  data.set_affordance_states(states);
  const torch::Tensor estimated = data.batch(all, stats).affordance;
  for (int64_t i = 0; i < data.num_samples(); ++i) {
    const auto [e, t] = data.locate(i);
    EXPECT_EQ(estimated[i].argmax().item<int64_t>(), states[e][t]) << i;
    EXPECT_EQ(labelled[i].argmax().item<int64_t>(), data.episode(e).labels[t]) << i;
    EXPECT_FLOAT_EQ(estimated[i].sum().item<float>(), 1.0f);
  }

  states[1].pop_back();
  try {
    data.set_affordance_states(states);
    FAIL() << "a short sequence was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              files[1] + ": affordance states: expected 10 steps as the episode, found 9");
  }
  states[1].push_back(3);
  EXPECT_THROW(data.set_affordance_states(states), Error);
  EXPECT_THROW(data.set_affordance_states({states[0]}), Error);
}

TEST(PolicyDataset, StatisticsAreActsClippedUnbiasedStd) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  Episode ep = synthetic_episode(10, 3, "sufficient");
  for (int64_t t = 0; t < 10; ++t) ep.qpos.row(t)[0] = 2.0f;  // constant: std clips to 0.01
  write_episode(dir + "/ep.hdf5", ep);
  PolicyDataset data({dir + "/ep.hdf5"}, tiny_model(false), tiny_data());
  const policy::NormStats s = data.compute_stats();
  EXPECT_NEAR(s.qpos.mean[0], 2.0, 1e-6);
  EXPECT_DOUBLE_EQ(s.qpos.std[0], 0.01);
  double mean = 0, m2 = 0;
  for (int64_t t = 0; t < 10; ++t) mean += ep.action.row(t)[5] / 10.0;
  for (int64_t t = 0; t < 10; ++t) m2 += std::pow(ep.action.row(t)[5] - mean, 2);
  EXPECT_NEAR(s.action.std[5], std::sqrt(m2 / 9.0), 1e-6);
}

TEST(PolicyDataset, CacheKeepsEpisodesWithinBudget) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  for (int i = 0; i < 3; ++i) {
    write_episode(dir + "/ep" + std::to_string(i) + ".hdf5", synthetic_episode(10, 10 + i, ""));
  }
  const models::ActOptions o = tiny_model(false);
  policy::PolicyDataConfig d = tiny_data();
  d.cache_mb = 1;  // one episode is ~0.1 MiB: all three fit
  PolicyDataset data({dir + "/ep0.hdf5", dir + "/ep1.hdf5", dir + "/ep2.hdf5"}, o, d);
  testing::internal::CaptureStderr();
  const int64_t one = data.episode(0).bytes();
  data.episode(1);
  data.episode(2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(data.cached_bytes(), 3 * one);
  d.cache_mb = 0;  // nothing fits: only the episode in use is held
  PolicyDataset uncached({dir + "/ep0.hdf5", dir + "/ep1.hdf5"}, o, d);
  testing::internal::CaptureStderr();
  EXPECT_EQ(uncached.episode(1).num_steps, 10);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");  // caching was switched off
  EXPECT_EQ(uncached.cached_bytes(), 0);
}

TEST(PolicyDataset, WarnsOnceWhenTheSplitOutgrowsTheCache) {
  const test::TempDir scratch("policy-data");
  const std::string& dir = scratch.path();
  std::vector<std::string> files;
  for (int i = 0; i < 3; ++i) {
    files.push_back(dir + "/ep" + std::to_string(i) + ".hdf5");
    write_episode(files.back(), synthetic_episode(40, 10 + i, ""));  // ~0.4 MiB each
  }
  policy::PolicyDataConfig d = tiny_data();
  d.cache_mb = 1;
  PolicyDataset data(files, tiny_model(false), d);
  testing::internal::CaptureStderr();
  for (int round = 0; round < 2; ++round) {
    for (int64_t i = 0; i < 3; ++i) EXPECT_EQ(data.episode(i).num_steps, 40);
  }
  const std::string warning = testing::internal::GetCapturedStderr();
  EXPECT_NE(warning.find("data.cache_mb (1 MB) holds fewer than its 3 episodes"), std::string::npos)
      << warning;
  EXPECT_EQ(warning.find("warning", warning.find("warning") + 1), std::string::npos) << warning;
  EXPECT_LE(data.cached_bytes(), 1024 * 1024);
}

TEST(PolicyRun, TrainsSavesStatsAndResumes) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  for (int i = 0; i < 5; ++i) {
    write_episode(data + "/ep" + std::to_string(i) + ".hdf5",
                  synthetic_episode(16, 20 + i, i % 2 ? "sufficient" : "insufficient"));
  }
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
  policy::PolicyTrainOptions options;
  options.data_dir = data;
  options.out_dir = out;
  options.progress = false;
  options.stop_at_step = 6;
  Json run = policy::train_policy_run(config, "test", options);
  EXPECT_EQ(run.at("status"), "stopped");
  for (const char* f : {"config.json", "run.json", "split.json", "stats.json", "metrics.jsonl",
                        "last.pt", "best.pt"}) {
    EXPECT_TRUE(path_exists(run_file(out, f))) << f;
  }
  options.resume = true;
  options.stop_at_step = 0;
  run = policy::train_policy_run(Json(), "test", options);
  EXPECT_EQ(run.at("status"), "finished");
  EXPECT_EQ(run.at("steps"), 12);
  const auto metrics = read_metrics(run_file(out, "metrics.jsonl"));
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
  load_checkpoint_weights(*pol.module(), run_file(out, "best.pt"));
  EXPECT_NEAR(pol.stats().action.mean[4], saved.action.mean[4], 1e-6);
  EXPECT_NEAR(pol.stats().sa.std[1], saved.sa.std[1], 1e-5);
}

TEST(PolicyRun, InitFineTunesFromAnotherRunWithItsOwnStatistics) {
  auto write_data = [](const test::TempDir& dir, float action_offset) {
    for (int i = 0; i < 5; ++i) {
      Episode ep = synthetic_episode(16, 40 + i, i % 2 ? "sufficient" : "insufficient");
      for (auto& v : ep.action.data) v += action_offset;
      write_episode(dir.file("ep" + std::to_string(i) + ".hdf5"), ep);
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
  policy::PolicyTrainOptions a;
  a.data_dir = data_a;
  a.out_dir = root + "/a";
  a.progress = false;
  policy::train_policy_run(config(6, 1e-3), "test", a);

  // One step at a vanishing learning rate: B's weights are A's, its statistics its own data's.
  policy::PolicyTrainOptions b = a;
  b.data_dir = data_b;
  b.out_dir = root + "/b";
  b.init_from = a.out_dir;
  Json frozen = config(1, 1e-12);
  frozen["model"]["lr_backbone"] = 1e-12;
  const Json run = policy::train_policy_run(frozen, "test", b);
  EXPECT_EQ(run.at("init_from").at("checkpoint"), run_file(a.out_dir, "last.pt"));
  EXPECT_EQ(run.at("init_from").at("step"), 6);
  policy::ActPolicy pol_a(tiny_model(true), {});
  policy::ActPolicy pol_b(tiny_model(true), {});
  policy::ActPolicy fresh(tiny_model(true), {});
  load_checkpoint_weights(*pol_a.module(), run_file(a.out_dir, "last.pt"));
  load_checkpoint_weights(*pol_b.module(), run_file(b.out_dir, "last.pt"));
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

  policy::PolicyTrainOptions missing = b;
  missing.out_dir = root + "/missing";
  missing.init_from = root + "/empty_run";
  std::filesystem::create_directory(missing.init_from);
  try {
    policy::train_policy_run(config(1, 1e-3), "test", missing);
    ADD_FAILURE() << "a missing init checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(root + "/empty_run/last.pt: expected a checkpoint"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(path_exists(missing.out_dir));
  Json wider = config(1, 1e-3);
  wider["model"]["d_model"] = 64;
  wider["model"]["dim_feedforward"] = 128;
  policy::PolicyTrainOptions mismatch = b;
  mismatch.out_dir = root + "/mismatch";
  try {
    policy::train_policy_run(wider, "test", mismatch);
    ADD_FAILURE() << "a checkpoint of another model size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a/last.pt: tensor 'model.action_head.weight': expected "
                                         "shape [14, 64] (from the config), found [14, 32]"),
              std::string::npos)
        << e.what();
  }
  policy::PolicyTrainOptions with_resume = b;
  with_resume.resume = true;
  EXPECT_THROW(policy::train_policy_run(Json(), "test", with_resume), UsageError);
}

torch::Tensor additional_positions(policy::ActPolicy& policy) {
  return policy.module()->named_parameters()["model.additional_pos_embed.weight"];
}

// data.affordance_from "estimator": the run trains on what a real estimator run confirms over
// its episodes, with the filter the bundle will have, and says so in run.json.
TEST(PolicyRun, TrainsOnTheEstimatorsFilteredAffordance) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  for (int i = 0; i < 5; ++i) {
    write_episode(data + "/ep" + std::to_string(i) + ".hdf5",
                  synthetic_episode(64, 80 + i, i % 2 ? "sufficient" : "insufficient"));
  }
  const test::TempDir root_scratch("policy-data");
  const std::string& root = root_scratch.path();
  Json estimator_config = Json::parse(test::tiny_estimator_config("cwt_cnn"));
  estimator_config["train"]["epochs"] = 2;
  EstimatorTrainOptions e;
  e.data_dir = data;
  e.out_dir = root + "/estimator";
  e.progress = false;
  train_estimator_run(estimator_config, "test", e);

  Json config = tiny_run_config(tiny_model(true), 2, 1e-3, 7u);
  config["data"]["affordance_from"] = "estimator";
  config["data"]["estimator"] = e.out_dir;
  config["data"]["estimator_online"] = {{"duration_ms", 200.0}};
  policy::PolicyTrainOptions options;
  options.data_dir = data;
  options.out_dir = root + "/policy";
  options.progress = false;
  const Json run = policy::train_policy_run(config, "test", options);
  ASSERT_TRUE(run.contains("affordance")) << run.dump();
  const Json& z = run.at("affordance");
  EXPECT_EQ(z.at("from"), "estimator");
  EXPECT_EQ(z.at("estimator"), e.out_dir);
  EXPECT_EQ(z.at("filter").at("duration_ms"), 200.0);
  EXPECT_EQ(z.at("filter").at("ema_alpha"), 0.5);  // the estimator run's own

  const EpisodeSplit split = read_split(run_file(options.out_dir, "split.json"));
  std::vector<std::string> train_paths;
  for (const auto& name : split.train) train_paths.push_back(data + "/" + name);
  const EstimatedAffordance expected =
      estimate_affordance_states(e.out_dir, train_paths, {{"duration_ms", 200.0}}, false);
  EXPECT_DOUBLE_EQ(z.at("label_agreement_train").get<double>(), expected.label_agreement);
  const Json saved = load_json_file(run_file(options.out_dir, "config.json"));
  EXPECT_EQ(saved.at("data").at("estimator_online").at("duration_ms"), 200.0);

  // A missing estimator run fails before any training, naming the folder.
  config["data"]["estimator"] = root + "/no_such_run";
  options.out_dir = root + "/policy2";
  try {
    policy::train_policy_run(config, "test", options);
    FAIL() << "a missing estimator run was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(root + "/no_such_run"), std::string::npos)
        << error.what();
  }

  // An estimator checkpoint shares no tensor with a policy: --init-partial refuses it rather
  // than train from a fresh start that the run would report as a warm one.
  const Json plain = tiny_run_config(tiny_model(true), 1, 1e-3, 7u);
  policy::PolicyTrainOptions from_estimator = options;
  from_estimator.out_dir = root + "/policy3";
  from_estimator.init_from = e.out_dir;
  from_estimator.init_partial = true;
  try {
    policy::train_policy_run(plain, "test", from_estimator);
    FAIL() << "a checkpoint with no tensor in common was accepted";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(run_file(e.out_dir, "last.pt")), std::string::npos) << message;
    EXPECT_NE(message.find("found none of"), std::string::npos) << message;
  }
  // Refused before the run folder is made and the data loads.
  EXPECT_FALSE(path_exists(from_estimator.out_dir));
}

TEST(PolicyRun, PartialInitCopiesTheMatchingTensorsAndListsTheRest) {
  const test::TempDir data_scratch("policy-data");
  const std::string& data = data_scratch.path();
  for (int i = 0; i < 5; ++i) {
    write_episode(data + "/ep" + std::to_string(i) + ".hdf5",
                  synthetic_episode(16, 60 + i, i % 2 ? "sufficient" : "insufficient"));
  }
  auto config = [](const models::ActOptions& model, int64_t steps, double lr) {
    return tiny_run_config(model, steps, lr, 7u);
  };
  models::ActOptions sa_only = tiny_model(true);
  sa_only.affordance_token = false;
  const models::ActOptions sa_ra = tiny_model(true);
  const test::TempDir root_scratch("policy-data");
  const std::string& root = root_scratch.path();
  policy::PolicyTrainOptions a;
  a.data_dir = data;
  a.out_dir = root + "/sa";
  a.progress = false;
  policy::train_policy_run(config(sa_only, 4, 1e-3), "test", a);

  // CACT(SA) -> CACT(SA+RA): one step at a vanishing learning rate keeps the copied weights.
  policy::PolicyTrainOptions b = a;
  b.out_dir = root + "/sa_ra";
  b.init_from = a.out_dir;
  b.init_partial = true;
  const Json run = policy::train_policy_run(config(sa_ra, 1, 1e-12), "test", b);
  const Json& init = run.at("init_from");
  EXPECT_TRUE(init.at("partial").get<bool>());
  EXPECT_EQ(init.at("step"), 4);
  const auto fresh = init.at("fresh").get<std::vector<std::string>>();
  EXPECT_EQ(fresh, (std::vector<std::string>{"model.affordance_proj.bias",
                                             "model.affordance_proj.weight"}));
  EXPECT_TRUE(init.at("unused").empty()) << init.dump();
  EXPECT_EQ(init.at("grown"), Json::array({"model.additional_pos_embed.weight"}));
  policy::ActPolicy pol_a(sa_only, {});
  policy::ActPolicy pol_b(sa_ra, {});
  load_checkpoint_weights(*pol_a.module(), run_file(a.out_dir, "last.pt"));
  load_checkpoint_weights(*pol_b.module(), run_file(b.out_dir, "last.pt"));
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
  EXPECT_EQ(init.at("loaded").get<size_t>() + init.at("grown").size() + fresh.size(), state_size);
  // The latent and proprio tokens keep their learned positions; the appended affordance
  // token's row is new.
  const torch::Tensor pos_a = additional_positions(pol_a);
  const torch::Tensor pos_b = additional_positions(pol_b);
  ASSERT_EQ(pos_b.size(0), pos_a.size(0) + 1);
  EXPECT_LT((pos_b.narrow(0, 0, pos_a.size(0)) - pos_a).abs().max().item<double>(), 1e-6);

  // CACT(SA+RA) -> ACT: the tactile encoder is left over, the proprio projection changes shape.
  policy::PolicyTrainOptions c = b;
  c.out_dir = root + "/act";
  c.init_from = b.out_dir;
  const Json act_run = policy::train_policy_run(config(tiny_model(false), 1, 1e-12), "test", c);
  const auto unused = act_run.at("init_from").at("unused").get<std::vector<std::string>>();
  EXPECT_NE(std::find(unused.begin(), unused.end(), "model.affordance_proj.weight"), unused.end());
  EXPECT_TRUE(std::any_of(unused.begin(), unused.end(), [](const std::string& name) {
    return name.rfind("model.sa_backbone.", 0) == 0;
  }));
  const auto act_fresh = act_run.at("init_from").at("fresh").get<std::vector<std::string>>();
  EXPECT_NE(std::find(act_fresh.begin(), act_fresh.end(), "model.input_proj_robot_state.weight"),
            act_fresh.end());

  policy::PolicyTrainOptions without_init = a;
  without_init.out_dir = root + "/no_init";
  without_init.init_partial = true;
  EXPECT_THROW(policy::train_policy_run(config(sa_ra, 1, 1e-3), "test", without_init), UsageError);
  EXPECT_FALSE(path_exists(without_init.out_dir));
}

}  // namespace
}  // namespace craft
