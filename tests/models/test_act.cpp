// ACT / CACT network, ResNet18, policy wrapper: shapes, parameter counts, loss, ensembling,
// queue, checkpoints, and a small overfit run.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "act_test_util.h"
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

int64_t trainable(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.requires_grad() ? p.numel() : 0;
  return n;
}

TEST(ResNet18, Layer4FeaturesAtStride32) {
  models::ResNet18 net;
  net->eval();
  const torch::Tensor y = net(torch::randn({2, 3, 64, 100}));
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{2, 512, 2, 4}));
}

TEST(ResNet18, ParameterCountsMatchTorchvision) {
  // torchvision resnet18: 11,689,512 = convs 11,166,912 + BN affine 9,600 + fc 513,000.
  EXPECT_EQ(trainable(*models::ResNet18()), 11166912);
  EXPECT_EQ(trainable(*models::ResNet18(models::ResNet18Options().frozen_bn(false))), 11176512);
  const auto state = models::module_state(*models::ResNet18());
  for (const char* key : {"conv1.weight", "bn1.running_var", "layer1.1.conv2.weight",
                          "layer2.0.downsample.0.weight", "layer4.1.bn2.bias"}) {
    EXPECT_TRUE(state.count(key)) << key;
  }
}

TEST(ResNet18, LoadsTorchvisionStyleWeightsAndRejectsMissingOnes) {
  const test::TempDir scratch("act");
  const std::string& dir = scratch.path();
  models::ResNet18 a, b;
  a->eval();
  b->eval();
  test::randomize_buffers(*a, 3);
  auto state = models::module_state(*a);
  state["fc.weight"] = torch::zeros({1000, 512});
  state["fc.bias"] = torch::zeros({1000});
  state["bn1.num_batches_tracked"] = torch::zeros({}, torch::kInt64);
  models::save_named_tensors(dir + "/r18.pt", state);
  models::load_resnet18_weights(b, dir + "/r18.pt");
  const torch::Tensor x = torch::randn({1, 3, 64, 64});
  EXPECT_TRUE(torch::equal(a(x), b(x)));

  state.erase("layer3.0.conv1.weight");
  models::save_named_tensors(dir + "/bad.pt", state);
  try {
    models::load_resnet18_weights(b, dir + "/bad.pt");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("layer3.0.conv1.weight"), std::string::npos) << e.what();
  }
}

TEST(ActPositions, SinusoidTableMatchesFormula) {
  const torch::Tensor t = models::sinusoid_table(7, 8);
  ASSERT_EQ(t.sizes(), (std::vector<int64_t>{1, 7, 8}));
  EXPECT_FLOAT_EQ(t[0][3][0].item<float>(), std::sin(3.0));
  EXPECT_FLOAT_EQ(t[0][3][1].item<float>(), std::cos(3.0));
  EXPECT_FLOAT_EQ(t[0][5][4].item<float>(), std::sin(5.0 / std::pow(10000.0, 4.0 / 8)));
  EXPECT_FLOAT_EQ(t[0][5][7].item<float>(), std::cos(5.0 / std::pow(10000.0, 6.0 / 8)));
}

TEST(ActPositions, Sine2dMatchesDetrFormula) {
  const int64_t h = 3, w = 4, d = 16, f = d / 2;
  const torch::Tensor p = models::sine_position_2d(h, w, d);
  ASSERT_EQ(p.sizes(), (std::vector<int64_t>{1, d, h, w}));
  for (int64_t y = 0; y < h; ++y) {
    for (int64_t x = 0; x < w; ++x) {
      const double ye = (y + 1) / (h + 1e-6) * 2 * M_PI, xe = (x + 1) / (w + 1e-6) * 2 * M_PI;
      for (int64_t i = 0; i < f; ++i) {
        const double dim_t = std::pow(10000.0, 2.0 * (i / 2) / f);
        // Channel i of each half interleaves sin (even i) and cos (odd i).
        const double ey = (i % 2 == 0) ? std::sin(ye / dim_t) : std::cos(ye / dim_t);
        const double ex = (i % 2 == 0) ? std::sin(xe / dim_t) : std::cos(xe / dim_t);
        EXPECT_NEAR(p[0][i][y][x].item<float>(), ey, 1e-5);
        EXPECT_NEAR(p[0][f + i][y][x].item<float>(), ex, 1e-5);
      }
    }
  }
}

TEST(Act, OutputShapesForEveryVariant) {
  for (int variant = 0; variant < 3; ++variant) {
    ActOptions o = test::small_cact_options();
    if (variant < 2) o.affordance_token = false;
    if (variant < 1) {
      o.sa_sensors = 0;
      o.qvel_dim = 0;
    }
    Act net(o);
    const ActInputs in = test::random_inputs(o, 3, 1);
    const auto out = net(in);
    EXPECT_EQ(out.actions.sizes(), (std::vector<int64_t>{3, o.chunk_size, o.action_dim}));
    EXPECT_EQ(out.is_pad_hat.sizes(), (std::vector<int64_t>{3, o.chunk_size, 1}));
    EXPECT_EQ(out.mu.sizes(), (std::vector<int64_t>{3, o.latent_dim}));
    ActInputs no_actions = in;
    no_actions.actions = torch::Tensor();
    net->eval();
    EXPECT_FALSE(net(no_actions).mu.defined());
  }
}

TEST(Act, BatchElementsAreIndependentInEval) {
  // Frozen BN and per-element attention: element 0 of a batch equals it alone.
  const ActOptions o = test::small_cact_options();
  Act net(o);
  net->eval();
  ActInputs in = test::random_inputs(o, 3, 5);
  in.actions = torch::Tensor();
  const torch::Tensor full = net(in).actions;
  ActInputs one = in;
  one.qpos = in.qpos.slice(0, 1, 2);
  one.qvel = in.qvel.slice(0, 1, 2);
  one.images = in.images.slice(0, 1, 2);
  one.sa = in.sa.slice(0, 1, 2);
  one.affordance = in.affordance.slice(0, 1, 2);
  EXPECT_LT((net(one).actions[0] - full[1]).abs().max().item<float>(), 1e-5);
}

TEST(Act, PaddedStepsDoNotReachThePosterior) {
  const ActOptions o = test::small_act_options();
  Act net(o);
  net->eval();
  ActInputs a = test::random_inputs(o, 2, 7, /*pad=*/2);
  ActInputs b = a;
  b.actions = a.actions.clone();
  b.actions[1].slice(0, o.chunk_size - 2).normal_();  // only padded steps change
  EXPECT_TRUE(torch::allclose(net(a).mu, net(b).mu, 1e-6, 1e-6));
  b.actions[1][0].add_(1.0);  // a valid step changes
  EXPECT_FALSE(torch::allclose(net(a).mu, net(b).mu, 1e-6, 1e-6));
}

TEST(Act, LossReductions) {
  ActOptions o = test::small_act_options();
  Act net(o);
  ActInputs in = test::random_inputs(o, 2, 9, /*pad=*/2);
  models::ActOutputs out;
  out.actions = torch::zeros_like(in.actions);
  out.mu = torch::zeros({2, o.latent_dim});
  out.logvar = torch::zeros({2, o.latent_dim});
  const torch::Tensor abs = in.actions.abs();
  const torch::Tensor valid = in.is_pad.logical_not().unsqueeze(-1).to(torch::kFloat32);
  const double masked_sum = (abs * valid).sum().item<double>();
  const double valid_elements = (o.chunk_size * 2 - 2) * o.action_dim;

  auto act = net->loss(out, in);
  EXPECT_NEAR(act.l1.item<double>(), masked_sum / abs.numel(), 1e-6);
  EXPECT_NEAR(act.kl.item<double>(), 0.0, 1e-9);
  net->options.loss_reduction = "valid_mean";
  auto valid_mean = net->loss(out, in);
  EXPECT_NEAR(valid_mean.l1.item<double>(), masked_sum / valid_elements, 1e-6);

  // KL of N(mu, sigma^2) against N(0, 1), summed over dims, mean over the batch.
  out.mu = torch::full({2, o.latent_dim}, 0.5);
  out.logvar = torch::full({2, o.latent_dim}, std::log(2.0));
  const double kl_per_dim = -0.5 * (1 + std::log(2.0) - 0.25 - 2.0);
  const auto with_kl = net->loss(out, in);
  EXPECT_NEAR(with_kl.kl.item<double>(), kl_per_dim * o.latent_dim, 1e-5);
  EXPECT_NEAR(with_kl.loss.item<double>(),
              with_kl.l1.item<double>() + 10.0 * with_kl.kl.item<double>(), 1e-5);
}

TEST(Act, BackboneParameterGroupsPartitionTheModel) {
  Act net(test::small_cact_options());
  int64_t backbone = 0, other = 0;
  for (const auto& p : net->backbone_parameters()) backbone += p.numel();
  for (const auto& p : net->non_backbone_parameters()) other += p.numel();
  EXPECT_EQ(backbone, 11166912 + trainable(*net->sa_backbone));
  EXPECT_EQ(backbone + other, trainable(*net));
}

TEST(Act, OptionsRejectBadValues) {
  ActOptions o = test::small_act_options();
  o.nheads = 3;
  EXPECT_THROW(o.validate("x.json"), Error);
  o = test::small_act_options();
  o.loss_reduction = "sum";
  try {
    o.validate("x.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.loss_reduction"), std::string::npos);
  }
  EXPECT_THROW(models::act_options_from_json(JsonFields(Json{{"d_modle", 8}}, "model", "x")),
               Error);
}

TEST(Act, ImageCropsRoundTripAndRejectBadBoxes) {
  const auto parse = [](const Json& crops) {
    return models::act_options_from_json(JsonFields(
        Json{{"cameras", {"global", "left_wrist"}}, {"image_crops", crops}}, "model", "x.json"));
  };
  const ActOptions o = parse({{"left_wrist", {0.25, 0.2, 0.75, 0.8}}});
  EXPECT_EQ(o.crop_of(0), models::ImageCrop{});
  EXPECT_EQ(o.crop_of(1), (models::ImageCrop{0.25, 0.2, 0.75, 0.8}));
  EXPECT_EQ(
      models::act_options_from_json(JsonFields(models::to_json(o), "model", "x.json")).image_crops,
      o.image_crops);
  const auto message = [&](const Json& crops) {
    try {
      parse(crops);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({{"top", {0.0, 0.0, 1.0, 1.0}}}),
            "x.json: model.image_crops.top: expected a camera of model.cameras, found \"top\"");
  EXPECT_EQ(message({{"global", {0.5, 0.0, 0.5, 1.0}}}),
            "x.json: model.image_crops.global: expected 0 <= top < bottom <= 1 and 0 <= left < "
            "right <= 1 (frame fractions), found [0.5,0.0,0.5,1.0]");
  EXPECT_EQ(message({{"global", {0.0, 0.0, 1.0}}}),
            "x.json: model.image_crops.global: expected [top, left, bottom, right] fractions, "
            "found [0.0,0.0,1.0]");
  EXPECT_EQ(message(Json::array({1, 2})),
            "x.json: model.image_crops: expected an object {camera: [top, left, bottom, right]}, "
            "found [1,2]");
}

TEST(PolicyConfig, ShippedConfigsParseAndActReferenceHasActsParameterCount) {
  const std::string dir = std::string(CRAFT_SOURCE_DIR) + "/configs/";
  for (const char* name : {"act.json", "cact_sa.json", "cact_sa_ra.json", "act_reference.json",
                           "act_cpu.json", "cact_sa_cpu.json", "cact_sa_ra_cpu.json"}) {
    SCOPED_TRACE(name);
    const Json config = load_config(dir + name, {});
    const policy::PolicyRunConfig run = policy::policy_run_config_from_json(config, name);
    const Json again = policy::to_json(run);
    EXPECT_EQ(policy::to_json(policy::policy_run_config_from_json(again, name)), again);
  }
  const Json report = policy::policy_parameter_report(load_config(dir + "act_reference.json", {}));
  EXPECT_EQ(report.at("num_params").get<int64_t>(), 51614095);
  EXPECT_EQ(report.at("modules").at("backbone").get<int64_t>(), 11166912);
  EXPECT_EQ(report.at("modules").at("transformer").get<int64_t>(), 22718592);
  EXPECT_EQ(report.at("modules").at("encoder").get<int64_t>(), 17332736);
}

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
  pc.action_frame = "relative";  // each chunk must carry the qpos of its own query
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
  pc.action_frame = "relative";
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
  const std::string& dir = scratch.path();
  const ActOptions o = test::small_act_options();
  policy::ActPolicy absolute(o, {});
  absolute.set_stats(some_stats(o));
  absolute.save(dir + "/policy.pt");
  policy::PolicyConfig pc;
  pc.action_frame = "relative";
  pc.n_action_steps = 1;
  pc.temporal_ensemble = true;
  pc.temporal_ensemble_coeff = 0.3;
  policy::ActPolicy relative(o, pc);
  relative.load(dir + "/policy.pt");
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
  const std::string& dir = scratch.path();
  const ActOptions o = test::small_cact_options();
  policy::ActPolicy a(o, {});
  a.set_stats(some_stats(o));
  a.save(dir + "/policy.pt");
  torch::manual_seed(99);
  policy::ActPolicy b(o, {});
  b.load(dir + "/policy.pt");
  EXPECT_EQ(b.stats().action.std, some_stats(o).action.std);
  const auto obs = observation(o, 3);
  EXPECT_TRUE(torch::equal(a.predict_chunk(obs), b.predict_chunk(obs)));
}

TEST(Act, OverfitsASmallSyntheticDataset) {
  // Actions are a fixed function of qpos and the image; a real AdamW loop must fit them.
  ActOptions o = test::small_act_options();
  o.image_height = 32;
  o.image_width = 32;
  // libtorch seeds its default generator from the OS: without this the initial weights, and so
  // the result, change from run to run.
  torch::manual_seed(21);
  Act net(o);
  const int64_t n = 8;
  ActInputs data = test::random_inputs(o, n, 21, 0);
  const torch::Tensor mix = torch::randn({o.qpos_dim, o.action_dim});
  const torch::Tensor steps = torch::linspace(0, 1, o.chunk_size).view({1, -1, 1});
  data.actions = torch::tanh(torch::matmul(data.qpos, mix)).unsqueeze(1) * (1 + steps) +
                 data.images.mean({1, 2, 3, 4}).view({-1, 1, 1});
  data.is_pad = torch::zeros({n, o.chunk_size}, torch::kBool);
  data.is_pad[n - 1].slice(0, 3).fill_(true);
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-3).weight_decay(1e-4));
  net->train();
  double first = 0.0, last = 0.0;
  for (int step = 0; step < 150; ++step) {
    const auto out = net(data);
    const auto loss = net->loss(out, data);
    opt.zero_grad();
    loss.loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), 10.0);
    opt.step();
    if (step == 0) first = loss.l1.item<double>();
    last = loss.l1.item<double>();
  }
  EXPECT_LT(last, 0.5 * first) << "first l1 " << first << ", last l1 " << last;
  net->eval();
  ActInputs eval = data;
  eval.actions = torch::Tensor();
  torch::NoGradGuard no_grad;
  const double eval_l1 = (net(eval).actions - data.actions).abs().mean().item<double>();
  EXPECT_LT(eval_l1, 0.5 * first) << "z = 0 predictions must fit too";
}

}  // namespace
}  // namespace craft
