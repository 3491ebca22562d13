// The ACT/CACT policy wrapper (policy/act_policy.h) and its config: validation, temporal
// ensembling, the chunk queue and its prefetch, relative actions, normalisation, saving.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "act_fixtures.h"
#include "core/config.h"
#include "core/error.h"
#include "models/act.h"
#include "models/resnet18.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "test_util.h"

namespace craft {
namespace {

using models::Act;
using models::ActInputs;
using models::ActOptions;

TEST(PolicyConfig, RejectsEnsemblingWithAQueue) {
  Json config = {{"kind", "policy"},
                 {"model", {{"type", "act"}, {"chunk_size", 10}}},
                 {"policy", {{"temporal_ensemble", true}, {"n_action_steps", 5}}}};
  try {
    policy::policy_run_config_from_json(config, "c.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("policy.n_action_steps"), std::string::npos) << e.what();
  }
}

/// The message policy_run_config_from_json(config, "c.json") throws, or "no error".
std::string config_error(const Json& config) {
  try {
    policy::policy_run_config_from_json(config, "c.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(PolicyConfig, RejectsAnUnknownActionFrameAndRelativeActionsOfAnotherWidth) {
  Json config = {{"kind", "policy"},
                 {"model", {{"type", "act"}, {"qpos_dim", 14}, {"action_dim", 12}}},
                 {"policy", {{"action_frame", "relative"}}}};
  EXPECT_EQ(config_error(config),
            "c.json: model.action_dim: expected model.qpos_dim = 14 with policy.action_frame "
            "\"relative\", found 12");
  config["model"]["action_dim"] = 14;
  EXPECT_NO_THROW(policy::policy_run_config_from_json(config, "c.json"));
  config["policy"]["action_frame"] = "delta";
  EXPECT_EQ(config_error(config),
            "c.json: policy.action_frame: expected \"absolute\" or \"relative\", found \"delta\"");
}

TEST(PolicyConfig, PrefetchNeedsAQueueAndRoomInTheChunk) {
  Json config = {{"kind", "policy"},
                 {"model", {{"type", "act"}, {"chunk_size", 10}}},
                 {"policy", {{"n_action_steps", 6}, {"prefetch_steps", 4}}}};
  EXPECT_EQ(config_error(config), "no error");
  const std::string range =
      "c.json: policy.prefetch_steps: expected in [0, n_action_steps = 6) with prefetch_steps + "
      "n_action_steps <= model.chunk_size = 10, found ";
  config["policy"]["prefetch_steps"] = 5;  // 5 + 6 > 10: the chunk ends before the queue does
  EXPECT_EQ(config_error(config), range + "5");
  config["policy"]["prefetch_steps"] = -1;
  EXPECT_EQ(config_error(config), range + "-1");
  config["policy"] = {{"n_action_steps", 3}, {"prefetch_steps", 3}};
  EXPECT_EQ(config_error(config),
            "c.json: policy.prefetch_steps: expected in [0, n_action_steps = 3) with "
            "prefetch_steps + n_action_steps <= model.chunk_size = 10, found 3");
  config["policy"] = {{"n_action_steps", 1}, {"temporal_ensemble", true}, {"prefetch_steps", 1}};
  EXPECT_EQ(config_error(config),
            "c.json: policy.prefetch_steps: expected 0 with policy.temporal_ensemble (every step "
            "queries), found 1");
  config["policy"] = {{"n_action_steps", 6}, {"hold_first_query", true}};
  EXPECT_EQ(config_error(config),
            "c.json: policy.hold_first_query: expected false without policy.prefetch_steps (the "
            "hold lasts prefetch_steps steps), found true");
  config["policy"]["prefetch_steps"] = 2;
  config["model"]["action_dim"] = 7;
  config["model"]["qpos_dim"] = 8;
  EXPECT_EQ(config_error(config),
            "c.json: model.action_dim: expected model.qpos_dim = 8 with policy.hold_first_query "
            "(the hold commands the qpos), found 7");
  config["model"]["action_dim"] = 8;
  EXPECT_EQ(config_error(config), "no error");
}

TEST(PolicyConfig, ChecksWhereTheAffordanceComesFrom) {
  Json config = {{"kind", "policy"},
                 {"model", {{"type", "act"}, {"affordance_token", true}}},
                 {"data", {{"affordance_from", "oracle"}}}};
  EXPECT_EQ(config_error(config),
            "c.json: data.affordance_from: expected \"labels\" or \"estimator\", found "
            "\"oracle\"");
  config["data"]["affordance_from"] = "estimator";
  EXPECT_EQ(config_error(config),
            "c.json: data.estimator: expected an estimator run folder (data.affordance_from "
            "\"estimator\"), found \"\"");
  config["data"]["estimator"] = "runs/estimator";
  config["data"]["estimator_online"] = {{"duration_ms", -1.0}};
  EXPECT_EQ(config_error(config),
            "c.json: data.estimator_online.duration_ms: expected >= 0, found -1.000000");
  config["data"]["estimator_online"] = {{"duration_ms", 400.0}};
  EXPECT_EQ(config_error(config), "no error");
  config["model"]["affordance_token"] = false;
  EXPECT_EQ(config_error(config),
            "c.json: data.affordance_from: expected \"labels\" for a model without the "
            "affordance token (model.affordance_token false), found \"estimator\"");
}

TEST(PolicyConfig, TakesAnyFiniteEnsembleCoefficient) {
  // LeRobot's ensembler: m < 0 weighs the newer predictions more.
  Json config = {{"kind", "policy"},
                 {"model", {{"type", "act"}, {"chunk_size", 10}}},
                 {"policy", {{"temporal_ensemble", true}, {"temporal_ensemble_coeff", -0.2}}}};
  EXPECT_NO_THROW(policy::policy_run_config_from_json(config, "c.json"));
  policy::PolicyConfig pc;
  pc.temporal_ensemble_coeff = std::numeric_limits<double>::infinity();
  try {
    pc.validate(ActOptions{}, "c.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "c.json: policy.temporal_ensemble_coeff: expected a finite number, found inf");
  }
}

/// ACT's offline ensembling (imitate_episodes.py), without the "!= 0" filter: step t averages
/// chunk_s[t - s] over s = max(0, t-k+1)..t with weights exp(-m*i), i = 0 for the oldest.
torch::Tensor brute_force_ensemble(const std::vector<torch::Tensor>& chunks, int64_t t, double m) {
  const int64_t k = chunks[0].size(0);
  torch::Tensor sum = torch::zeros_like(chunks[0][0], torch::kFloat64);
  double wsum = 0.0;
  int64_t i = 0;
  for (int64_t s = std::max<int64_t>(0, t - k + 1); s <= t; ++s, ++i) {
    const double w = std::exp(-m * static_cast<double>(i));
    sum += w * chunks[s][t - s].to(torch::kFloat64);
    wsum += w;
  }
  return sum / wsum;
}

TEST(TemporalEnsembler, MatchesActsBruteForce) {
  const int64_t k = 5, a = 3, steps = 13;
  for (double m : {0.01, 0.5, -0.2}) {
    policy::TemporalEnsembler ens(m, k);
    torch::manual_seed(11);
    std::vector<torch::Tensor> chunks;
    for (int64_t t = 0; t < steps; ++t) {
      chunks.push_back(torch::randn({k, a}));
      if (t == 4) chunks.back()[2][1] = 0.0f;  // an exact zero stays in (no "!= 0" filter)
      const torch::Tensor got = ens.update(chunks.back().unsqueeze(0))[0];
      const torch::Tensor want = brute_force_ensemble(chunks, t, m);
      EXPECT_LT((got.to(torch::kFloat64) - want).abs().max().item<double>(), 1e-6)
          << "m=" << m << " t=" << t;
    }
    ens.reset();
    const torch::Tensor first = torch::randn({1, k, a});
    EXPECT_TRUE(torch::allclose(ens.update(first)[0], first[0][0]));
  }
}

policy::PolicyObservation observation(const ActOptions& o, int64_t t) {
  policy::PolicyObservation obs;
  torch::manual_seed(100 + t);
  for (int64_t c = 0; c < o.num_cameras(); ++c) {
    obs.images.push_back(torch::randint(0, 256, {48, 40, 3}, torch::kUInt8));
  }
  obs.qpos = torch::randn({o.qpos_dim});
  if (o.qvel_dim > 0) obs.qvel = torch::randn({o.qvel_dim});
  if (o.sa_sensors > 0) obs.sa = torch::rand({o.sa_sensors, o.sa_height, o.sa_width});
  if (o.affordance_token) obs.affordance = torch::softmax(torch::randn({3}), 0);
  return obs;
}

policy::NormStats some_stats(const ActOptions& o) {
  policy::NormStats s;
  auto fill = [](int64_t n, double mean, double std) {
    return policy::FeatureStats{std::vector<double>(n, mean), std::vector<double>(n, std)};
  };
  s.qpos = fill(o.qpos_dim, 0.3, 2.0);
  s.qvel = fill(o.qvel_dim, -0.1, 0.5);
  s.action = fill(o.action_dim, 1.5, 3.0);
  s.sa = fill(o.sa_sensors, 0.2, 0.7);
  return s;
}

/// Gives `pol` (of options `o`) some_stats(o) and saves it as policy.pt in `dir`; returns the
/// checkpoint's path.
std::string save_with_stats(policy::ActPolicy& pol, const ActOptions& o, const test::TempDir& dir) {
  pol.set_stats(some_stats(o));
  const std::string checkpoint = dir.file("policy.pt");
  pol.save(checkpoint);
  return checkpoint;
}

TEST(ActPolicy, QueueQueriesEveryNActionSteps) {
  const ActOptions o = test::small_cact_options();
  policy::PolicyConfig pc;
  pc.n_action_steps = 4;
  policy::ActPolicy pol(o, pc);
  pol.set_stats(some_stats(o));
  std::vector<torch::Tensor> chunks;
  for (int64_t t = 0; t < 10; ++t) chunks.push_back(pol.predict_chunk(observation(o, t)));
  pol.reset();
  for (int64_t t = 0; t < 10; ++t) {
    const int64_t query = t - t % 4;
    const torch::Tensor got = pol.select_action(observation(o, t));
    EXPECT_TRUE(torch::allclose(got, chunks[query][t - query], 1e-5, 1e-6)) << "t=" << t;
  }
  pol.reset();  // a new episode queries at once
  EXPECT_TRUE(torch::allclose(pol.select_action(observation(o, 7)), chunks[7][0], 1e-5, 1e-6));
}

// With prefetch p the query for the next n actions starts when p are left, with that step's
// observation, and its actions are taken from index p on: step t >= n executes the chunk of
// step b n - p (b = t / n) at index t - (b n - p), whatever the query's timing.
TEST(ActPolicy, PrefetchStartsTheNextQueryEarlyAndAlignsItsChunk) {
  ActOptions o = test::small_cact_options();
  o.action_dim = o.qpos_dim;  // relative actions add the query's qpos
  const int64_t n = 3, p = 1;
  ASSERT_GE(o.chunk_size, n + p);
  policy::PolicyConfig pc;
  pc.n_action_steps = n;
  pc.prefetch_steps = p;
  pc.action_frame =
      policy::ActionFrame::kRelative;  // each chunk must carry the qpos of its own query
  policy::ActPolicy pol(o, pc);
  pol.set_stats(some_stats(o));
  std::vector<torch::Tensor> chunks;
  for (int64_t t = 0; t < 11; ++t) chunks.push_back(pol.predict_chunk(observation(o, t)));
  for (int episode = 0; episode < 2; ++episode) {
    pol.reset();
    for (int64_t t = 0; t < 11; ++t) {
      const int64_t query = t < n ? 0 : t / n * n - p;
      const torch::Tensor got = pol.select_action(observation(o, t));
      EXPECT_TRUE(torch::allclose(got, chunks[query][t - query], 1e-5, 1e-6))
          << "episode " << episode << " t=" << t << " query " << query;
    }
  }
  // A reset with a query in flight (started at t = 2) drops it: the new episode queries its
  // own first observation.
  pol.reset();
  for (int64_t t = 0; t < n; ++t) pol.select_action(observation(o, t));
  pol.reset();
  EXPECT_TRUE(torch::allclose(pol.select_action(observation(o, 7)), chunks[7][0], 1e-5, 1e-6));
}

// With hold_first_query the first query also runs in the background: steps 0..p-1 command
// step 0's qpos, and its chunk runs from index 0 at step p. The later queries are prefetched
// as without the hold, each n steps after the last, from index p.
TEST(ActPolicy, HoldFirstQueryHoldsThePoseWhileTheFirstChunkIsComputed) {
  ActOptions o = test::small_cact_options();
  o.action_dim = o.qpos_dim;  // the hold commands the qpos
  const int64_t n = 3, p = 2;
  ASSERT_GE(o.chunk_size, n + p);
  policy::PolicyConfig pc;
  pc.n_action_steps = n;
  pc.prefetch_steps = p;
  pc.hold_first_query = true;
  pc.action_frame = policy::ActionFrame::kRelative;
  policy::ActPolicy pol(o, pc);
  pol.set_stats(some_stats(o));
  std::vector<torch::Tensor> chunks;
  for (int64_t t = 0; t < 12; ++t) chunks.push_back(pol.predict_chunk(observation(o, t)));
  const torch::Tensor start_pose = observation(o, 0).qpos;
  for (int episode = 0; episode < 2; ++episode) {
    pol.reset();
    for (int64_t t = 0; t < 12; ++t) {
      const torch::Tensor got = pol.select_action(observation(o, t));
      if (t < p) {
        EXPECT_TRUE(torch::equal(got, start_pose)) << "episode " << episode << " t=" << t;
        continue;
      }
      const int64_t query = (t - p) / n * n;
      const int64_t index = query == 0 ? t - p : t - query;
      EXPECT_TRUE(torch::allclose(got, chunks[query][index], 1e-5, 1e-6))
          << "episode " << episode << " t=" << t << " query " << query << " index " << index;
    }
  }
  // A reset during the hold drops the held query: the new episode holds its own first pose.
  pol.reset();
  pol.select_action(observation(o, 4));
  pol.reset();
  EXPECT_TRUE(torch::equal(pol.select_action(observation(o, 7)), observation(o, 7).qpos));
  EXPECT_TRUE(torch::equal(pol.select_action(observation(o, 8)), observation(o, 7).qpos));
  EXPECT_TRUE(torch::allclose(pol.select_action(observation(o, 9)), chunks[7][0], 1e-5, 1e-6));
}

TEST(ActPolicy, TemporalEnsemblingAveragesEveryQuery) {
  const ActOptions o = test::small_act_options();
  policy::PolicyConfig pc;
  pc.n_action_steps = 1;
  pc.temporal_ensemble = true;
  pc.temporal_ensemble_coeff = 0.3;
  policy::ActPolicy pol(o, pc);
  pol.set_stats(some_stats(o));
  std::vector<torch::Tensor> chunks;
  for (int64_t t = 0; t < 9; ++t) {
    chunks.push_back(pol.predict_chunk(observation(o, t)));
    const torch::Tensor want = brute_force_ensemble(chunks, t, 0.3);
    const torch::Tensor got = pol.select_action(observation(o, t));
    EXPECT_LT((got.to(torch::kFloat64) - want).abs().max().item<double>(), 1e-4) << "t=" << t;
  }
}

TEST(ActPolicy, RelativeActionsAddTheQueryQposAndEnsembleAbsoluteTargets) {
  const test::TempDir scratch("act");
  const ActOptions o = test::small_act_options();
  policy::ActPolicy absolute(o, {});
  const std::string checkpoint = save_with_stats(absolute, o, scratch);
  policy::PolicyConfig pc;
  pc.action_frame = policy::ActionFrame::kRelative;
  pc.n_action_steps = 1;
  pc.temporal_ensemble = true;
  pc.temporal_ensemble_coeff = 0.3;
  policy::ActPolicy relative(o, pc);
  relative.load(checkpoint);
  std::vector<torch::Tensor> chunks;
  for (int64_t t = 0; t < 8; ++t) {
    const policy::PolicyObservation obs = observation(o, t);
    chunks.push_back(relative.predict_chunk(obs));
    EXPECT_TRUE(torch::allclose(chunks.back(), absolute.predict_chunk(obs) + obs.qpos, 1e-5, 1e-5))
        << "t=" << t;
    // Each chunk is averaged in with the qpos of its own query, not the current one.
    const torch::Tensor want = brute_force_ensemble(chunks, t, 0.3);
    const torch::Tensor got = relative.select_action(obs);
    EXPECT_LT((got.to(torch::kFloat64) - want).abs().max().item<double>(), 1e-4) << "t=" << t;
  }
}

TEST(ActPolicy, NormalisesInputsAndUnnormalisesActions) {
  ActOptions o = test::small_cact_options();
  policy::PolicyConfig pc;
  policy::ActPolicy pol(o, pc);
  const policy::NormStats stats = some_stats(o);
  pol.set_stats(stats);
  const policy::PolicyObservation obs = observation(o, 1);
  const ActInputs in = pol.make_inputs(obs);
  EXPECT_TRUE(torch::allclose(in.qpos[0], (obs.qpos - 0.3) / 2.0));
  EXPECT_TRUE(torch::allclose(in.qvel[0], (obs.qvel + 0.1) / 0.5));
  EXPECT_EQ(in.images.sizes(), (std::vector<int64_t>{1, 2, 3, o.image_height, o.image_width}));
  EXPECT_TRUE(torch::allclose(in.affordance[0].sum(), torch::tensor(1.0f)));
  EXPECT_EQ(in.affordance[0].max().item<float>(), 1.0f);  // one-hot by default
  // Same-size images: only /255 and ImageNet mean/std.
  const torch::Tensor img =
      torch::randint(0, 256, {o.image_height, o.image_width, 3}, torch::kUInt8);
  const torch::Tensor x = policy::preprocess_images(img, o.image_height, o.image_width);
  EXPECT_NEAR(x[1][5][7].item<float>(), (img[5][7][1].item<float>() / 255.0f - 0.456f) / 0.224f,
              1e-5);
  const torch::Tensor chunk = pol.predict_chunk(obs);
  torch::NoGradGuard no_grad;
  pol.network()->eval();
  const torch::Tensor raw = pol.network()(in).actions[0] * 3.0 + 1.5;
  EXPECT_TRUE(torch::allclose(chunk, raw, 1e-5, 1e-5));
}

TEST(ActPolicy, ImageCropsCutTheRegionBeforeTheResize) {
  // Pixel value = 10 * row + col: a crop at the input size must keep the pixels exactly, and a
  // crop twice the input size must give INTER_AREA's 2x2 block means.
  const int64_t h0 = 12, w0 = 16;
  const torch::Tensor img = (10 * torch::arange(h0).view({h0, 1, 1}) +
                             torch::arange(w0).view({1, w0, 1}) + torch::zeros({1, 1, 3}))
                                .to(torch::kUInt8);
  const auto pixel = [](const torch::Tensor& x, int64_t r, int64_t c) {
    return x[0][r][c].item<float>() * 0.229f + 0.485f;
  };
  const torch::Tensor same = policy::preprocess_images(img, 6, 8, {0.25, 0.25, 0.75, 0.75});
  for (int64_t r = 0; r < 6; ++r) {
    for (int64_t c = 0; c < 8; ++c) {
      EXPECT_NEAR(pixel(same, r, c) * 255.0f, 10.0f * (r + 3) + (c + 4), 1e-3) << r << "," << c;
    }
  }
  const torch::Tensor half = policy::preprocess_images(img, 3, 4, {0.25, 0.25, 0.75, 0.75});
  for (int64_t r = 0; r < 3; ++r) {
    for (int64_t c = 0; c < 4; ++c) {
      const float mean = 10.0f * (3 + 2 * r + 0.5f) + (4 + 2 * c + 0.5f);
      EXPECT_NEAR(pixel(half, r, c) * 255.0f, mean, 0.51f) << r << "," << c;
    }
  }
  // The policy crops each camera as model.image_crops says.
  ActOptions o = test::small_cact_options();
  o.image_height = 6;
  o.image_width = 8;
  o.image_crops[o.cameras.back()] = {0.25, 0.25, 0.75, 0.75};
  policy::ActPolicy pol(o, policy::PolicyConfig{});
  pol.set_stats(some_stats(o));
  policy::PolicyObservation obs = observation(o, 1);
  for (auto& image : obs.images) image = img;
  const ActInputs in = pol.make_inputs(obs);
  EXPECT_TRUE(torch::allclose(in.images[0][o.num_cameras() - 1], same));
  EXPECT_FALSE(torch::allclose(in.images[0][0], same));
}

TEST(ActPolicy, CheckpointKeepsWeightsAndStats) {
  const test::TempDir scratch("act");
  const ActOptions o = test::small_cact_options();
  policy::ActPolicy a(o, {});
  const std::string checkpoint = save_with_stats(a, o, scratch);
  torch::manual_seed(99);
  policy::ActPolicy b(o, {});
  b.load(checkpoint);
  EXPECT_EQ(b.stats().action.std, some_stats(o).action.std);
  const auto obs = observation(o, 3);
  EXPECT_TRUE(torch::equal(a.predict_chunk(obs), b.predict_chunk(obs)));
}

}  // namespace
}  // namespace craft
