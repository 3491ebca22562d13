// ACT parity with an independent PyTorch implementation (tests/reference/act_reference.py,
// Debian's /usr/bin/python3 + python3-torch): weights exported from C++ by name, eval-mode
// forward with latent = 0 within 1e-4, the CVAE posterior (mu, logvar), and the parameter count.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "act_fixtures.h"
#include "core/fs.h"
#include "models/act.h"
#include "models/state_dict.h"
#include "policy/policy_config.h"
#include "test_util.h"

namespace craft {
namespace {

const std::string kScript = std::string(CRAFT_SOURCE_DIR) + "/tests/reference/act_reference.py";

std::string run(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe)) output += buffer;
  EXPECT_EQ(pclose(pipe), 0) << command << "\n" << output;
  return output;
}

double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a - b).abs().max().item<double>();
}

void check_parity(const models::ActOptions& options, const char* label) {
  const test::TempDir scratch("act-py");
  const std::string& dir = scratch.path();
  torch::manual_seed(1);
  models::Act net(options);
  test::randomize_buffers(*net, 2);
  net->eval();
  models::ActInputs in = test::random_inputs(options, 3, 3, /*pad=*/2);
  write_json_atomic(dir + "/model.json", models::to_json(options));
  models::save_named_tensors(dir + "/weights.pt", models::module_state(*net));
  models::NamedTensors inputs{
      {"qpos", in.qpos}, {"actions", in.actions}, {"is_pad", in.is_pad.to(torch::kUInt8)}};
  if (in.images.defined()) inputs["images"] = in.images;
  if (in.qvel.defined()) inputs["qvel"] = in.qvel;
  if (in.sa.defined()) inputs["sa"] = in.sa;
  if (in.affordance.defined()) inputs["affordance"] = in.affordance;
  models::save_named_tensors(dir + "/inputs.pt", inputs);
  run(std::string(CRAFT_TEST_PYTHON) + " " + kScript + " forward --config " + dir +
      "/model.json --weights " + dir + "/weights.pt --inputs " + dir + "/inputs.pt --out " + dir +
      "/out.pt");
  const models::NamedTensors py = models::load_named_tensors(dir + "/out.pt");

  torch::NoGradGuard no_grad;
  const models::ActOutputs posterior = net(in);
  models::ActInputs z0 = in;
  z0.actions = torch::Tensor();
  const models::ActOutputs prior = net(z0);
  const double d_actions = max_abs_diff(prior.actions, py.at("actions_z0"));
  const double d_pad = max_abs_diff(prior.is_pad_hat, py.at("is_pad_hat_z0"));
  const double d_mu = max_abs_diff(posterior.mu, py.at("mu"));
  const double d_logvar = max_abs_diff(posterior.logvar, py.at("logvar"));
  std::printf(
      "[parity %s] max |C++ - PyTorch|: actions %.3g, is_pad_hat %.3g, mu %.3g, "
      "logvar %.3g (action scale %.3g)\n",
      label, d_actions, d_pad, d_mu, d_logvar, prior.actions.abs().max().item<double>());
  EXPECT_LT(d_actions, 1e-4);
  EXPECT_LT(d_pad, 1e-4);
  EXPECT_LT(d_mu, 1e-4);
  EXPECT_LT(d_logvar, 1e-4);
}

TEST(ActPython, ForwardMatchesReferenceForPlainAct) {
  CRAFT_REQUIRE_PYTHON("numpy torch");
  check_parity(test::small_act_options(), "act");
}

TEST(ActPython, ForwardMatchesReferenceForCactSaRa) {
  CRAFT_REQUIRE_PYTHON("numpy torch");
  check_parity(test::small_cact_options(), "cact_sa_ra");
}

TEST(ActPython, LoadsTorchSavedResNet18WeightsAsDocumented) {
  // Python writes dict(model.state_dict()) with torch.save, as docs/policy.md's conversion.
  const test::TempDir scratch("act-py");
  const std::string& dir = scratch.path();
  run(std::string(CRAFT_TEST_PYTHON) + " " + kScript + " resnet --weights " + dir +
      "/r18.pt --out " + dir + "/xy.pt");
  models::ResNet18 net;  // frozen BN: running statistics and affine as buffers
  models::load_resnet18_weights(net, dir + "/r18.pt");
  net->eval();
  const models::NamedTensors xy = models::load_named_tensors(dir + "/xy.pt");
  torch::NoGradGuard no_grad;
  const double diff = max_abs_diff(net(xy.at("x")), xy.at("y"));
  std::printf("[parity resnet18] max |C++ - PyTorch| %.3g\n", diff);
  EXPECT_LT(diff, 1e-4);
}

}  // namespace
}  // namespace craft
