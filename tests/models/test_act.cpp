// ACT / CACT network and ResNet18: shapes, parameter counts, loss, options, and a small
// overfit run.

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
  net->options.loss_reduction = models::LossReduction::kValidMean;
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
  try {
    models::act_options_from_json(JsonFields(Json{{"loss_reduction", "sum"}}, "model", "x.json"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "x.json: model.loss_reduction: expected \"act_mean\" or \"valid_mean\", "
                 "found \"sum\"");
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
  EXPECT_LT(eval_l1, 0.5 * first) << "latent = 0 predictions must fit too";
}

}  // namespace
}  // namespace craft
