// The policy dataset (datasets/policy_dataset.h): ACT's chunk padding, relative chunks, crops,
// affordance states, statistics and the episode cache, on small synthetic episodes.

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
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "policy_fixtures.h"
#include "test_util.h"

namespace craft {
namespace {

using namespace policy_fixtures;

TEST(PolicyDataset, ChunksArePaddedAsAct) {
  const test::TempDir scratch("policy-data");
  const std::vector<std::string> files =
      write_synthetic_episodes(scratch.path(), {20, 12}, 1, "sufficient");
  const models::ActOptions o = tiny_model(true);
  datasets::PolicyDataset data(files, o, tiny_data());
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
  const Episode ep1 = datasets::read_episode(files[1], {false, {}});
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
  const std::vector<std::string> files =
      write_synthetic_episodes(scratch.path(), {20, 12}, 1, "sufficient");
  const models::ActOptions o = tiny_model(false);
  datasets::PolicyDataset data(files, o, tiny_data(), /*relative_actions=*/true);
  const policy::NormStats stats = data.compute_stats();
  // The statistics run over every valid (t, j) target of every chunk.
  std::vector<double> deltas;
  for (const std::string& file : files) {
    const Episode ep = datasets::read_episode(file, {false, {}});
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
  const Episode ep1 = datasets::read_episode(files[1], {false, {}});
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
  datasets::write_episode(dir + "/ep0.hdf5", synthetic_episode(6, 3, "sufficient"));
  models::ActOptions o = tiny_model(false);
  o.image_crops["left_wrist"] = {0.25, 0.25, 0.75, 0.75};
  datasets::PolicyDataset data({dir + "/ep0.hdf5"}, o, tiny_data());
  const models::ActInputs in = data.batch({4}, data.compute_stats(), torch::kCPU);
  const Episode ep = datasets::read_episode(dir + "/ep0.hdf5");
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
  const std::vector<std::string> files =
      write_synthetic_episodes(scratch.path(), {9, 10}, 60, "sufficient");
  datasets::PolicyDataset data(files, tiny_model(true), tiny_data());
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
  datasets::write_episode(dir + "/ep.hdf5", ep);
  datasets::PolicyDataset data({dir + "/ep.hdf5"}, tiny_model(false), tiny_data());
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
  const std::vector<std::string> files =
      write_synthetic_episodes(scratch.path(), {10, 10, 10}, 10, "");
  const models::ActOptions o = tiny_model(false);
  policy::PolicyDataConfig d = tiny_data();
  d.cache_mb = 1;  // one episode is ~0.1 MiB: all three fit
  datasets::PolicyDataset data(files, o, d);
  testing::internal::CaptureStderr();
  const int64_t one = data.episode(0).bytes();
  data.episode(1);
  data.episode(2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(data.cached_bytes(), 3 * one);
  d.cache_mb = 0;  // nothing fits: only the episode in use is held
  datasets::PolicyDataset uncached({files[0], files[1]}, o, d);
  testing::internal::CaptureStderr();
  EXPECT_EQ(uncached.episode(1).num_steps, 10);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");  // caching was switched off
  EXPECT_EQ(uncached.cached_bytes(), 0);
}

TEST(PolicyDataset, WarnsOnceWhenTheSplitOutgrowsTheCache) {
  const test::TempDir scratch("policy-data");
  // Three 40-step episodes, ~0.4 MiB each.
  const std::vector<std::string> files =
      write_synthetic_episodes(scratch.path(), {40, 40, 40}, 10, "");
  policy::PolicyDataConfig d = tiny_data();
  d.cache_mb = 1;
  datasets::PolicyDataset data(files, tiny_model(false), d);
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

}  // namespace
}  // namespace craft
