// `craft export --onnx`: the estimators of both kinds, a small ACT and a small CACT(SA+RA),
// trained here, exported as ONNX; ONNX Runtime (onnxruntime-node under Debian's node) gives the
// C++ forward's outputs within 1e-4 on fresh inputs at another batch size; every file passes
// onnx.checker; a tampered file is refused by its checksum; an ONNX-only bundle holds no
// libtorch weights and the C++ runtime says it cannot run it yet (exit 2).

#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "core/config.h"
#include "core/fs.h"
#include "core/npy.h"
#include "craft/runtime.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator_fixtures.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "policy_fixtures.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

namespace fs = std::filesystem;

constexpr double kParityTolerance = 1e-4;
constexpr int64_t kBatch = 3;  // the probe the export checks its mirror with has batch 2

Json policy_config(bool tactile) {
  Json model = {{"type", "act"},     {"cameras", {"global"}}, {"image_height", 32},
                {"image_width", 32}, {"qpos_dim", 16},        {"action_dim", 16},
                {"chunk_size", 5},   {"d_model", 32},         {"dim_feedforward", 64},
                {"nheads", 2},       {"enc_layers", 1},       {"vae_enc_layers", 1},
                {"dec_layers", 1},   {"latent_dim", 4}};
  if (tactile) {
    model.update({{"qvel_dim", 16}, {"sa_sensors", 2}, {"affordance_token", true}});
  }
  Json config = {{"kind", "policy"},
                 {"model", model},
                 {"policy", {{"n_action_steps", 1}, {"temporal_ensemble", true}}}};
  config.update(policy_fixtures::four_step_training());
  return config;
}

NdArray<float> to_array(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  NdArray<float> a(c.sizes().vec());
  std::copy(c.data_ptr<float>(), c.data_ptr<float>() + c.numel(), a.data.data());
  return a;
}

torch::Tensor from_npy(const std::string& path) {
  NdArray<float> a = read_npy_float(path);
  return torch::from_blob(a.data.data(), a.shape, torch::kFloat32).clone();
}

/// Runs `model` under ONNX Runtime on `inputs` (by ONNX name); returns output `name`.
torch::Tensor onnx_runtime(const std::string& model, const models::NamedTensors& inputs,
                           const std::string& name, const test::TempDir& dir) {
  make_dirs(dir.file("in"));
  for (const auto& [input, tensor] : inputs) {
    write_npy(dir.file("in/" + input + ".npy"), to_array(tensor));
  }
  const auto r =
      test::run_command("node " + std::string(CRAFT_SOURCE_DIR) + "/scripts/ort_run.mjs " + model +
                        " " + dir.file("in") + " " + dir.file("out"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  return r.exit_code == 0 ? from_npy(dir.file("out/" + name + ".npy")) : torch::Tensor();
}

double max_abs_error(const torch::Tensor& a, const torch::Tensor& b) {
  if (!a.defined() || !b.defined() || a.sizes() != b.sizes()) return 1e30;
  return (a - b).abs().max().item<double>();
}

class OnnxExport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new test::TempDir();
    const std::string data = test::write_episodes(root_->file("data"), 10, 60, true);
    const std::string cwt = test::write_paper_estimator_config(root_->file("cwt.json"));
    write_file_atomic(root_->file("seq.json"), test::tiny_estimator_config("seq_mlp"));
    for (const auto& [name, config] :
         {std::pair{"cwt_cnn", cwt}, {"seq_mlp", root_->file("seq.json")}}) {
      const auto r = test::run_craft("-q --threads 1 train --config " + config + " --data " + data +
                                     " --out " + root_->file(name) +
                                     " --set train.epochs=1 --set data.windows_per_class=8" +
                                     test::kOnlyFailureAfterTheHistory);
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    for (const bool tactile : {false, true}) {
      const std::string name = tactile ? "cact" : "act";
      write_json_atomic(root_->file(name + ".json"), policy_config(tactile));
      const auto r = test::run_craft("-q train --config " + root_->file(name + ".json") +
                                     " --data " + data + " --out " + root_->file(name));
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
  }
  static void TearDownTestSuite() { delete root_; }

  /// Exports `estimator` (and `policy`) with `flags` into a new bundle; returns its folder.
  static std::string export_bundle(const std::string& estimator, const std::string& policy,
                                   const std::string& flags, const std::string& name) {
    const auto r = test::run_craft("export --estimator " + root_->file(estimator) + " --policy " +
                                   (policy == "scripted" ? policy : root_->file(policy)) + " " +
                                   flags + " --out " + root_->file(name));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("estimator.onnx: opset 17"), std::string::npos) << r.out;
    return root_->file(name);
  }
  static test::TempDir* root_;
};

test::TempDir* OnnxExport::root_ = nullptr;

TEST_F(OnnxExport, EstimatorsOfBothKindsMatchOnnxRuntime) {
  CRAFT_REQUIRE_PYTHON("torch onnx");
  for (const char* kind : {"cwt_cnn", "seq_mlp"}) {
    const std::string bundle = export_bundle(kind, "scripted", "--onnx", std::string(kind) + "_b");
    const Json manifest = load_json_file(bundle + "/manifest.json");
    EXPECT_EQ(manifest["backends"], Json({"libtorch", "onnx"}));
    EXPECT_TRUE(manifest["files"].contains("estimator.onnx")) << manifest["files"].dump();
    const Json& onnx = manifest["models"]["estimator"]["onnx"];
    EXPECT_EQ(onnx["opset"], 17);
    EXPECT_LE(onnx["mirror_max_abs_err"].get<double>(), kParityTolerance);
    EXPECT_EQ(onnx["inputs"][0]["shape"][0], -1) << "the batch dimension is dynamic";

    const estimator::EstimatorConfig config = estimator::estimator_config_from_json(
        load_json_file(bundle + "/estimator/config.json"), "estimator config");
    const auto shape =
        manifest["models"]["estimator"]["input"]["shape"].get<std::vector<int64_t>>();
    estimator::EstimatorNet net = estimator::make_estimator_net(config.model, shape);
    models::load_module_state(
        *net.module, models::load_named_tensors(bundle + "/estimator/weights.pt"), "weights");
    net.module->eval();
    std::vector<int64_t> batched = shape;
    batched.insert(batched.begin(), kBatch);
    auto generator = at::detail::createCPUGenerator(7);
    const torch::Tensor x = torch::randn(batched, generator) * 3.0;
    torch::NoGradGuard no_grad;
    const torch::Tensor expected = net.forward(x);
    test::TempDir scratch;
    const std::string input = onnx["inputs"][0]["name"].get<std::string>();
    const double err = max_abs_error(
        onnx_runtime(bundle + "/estimator.onnx", {{input, x}}, "logits", scratch), expected);
    std::cout << kind << " estimator: ONNX Runtime vs C++ max abs error " << err << "\n";
    EXPECT_LE(err, kParityTolerance) << kind;
  }
}

/// The largest difference between policy.onnx under ONNX Runtime and the C++ forward of the
/// bundle's policy weights, on seeded inputs at batch kBatch.
double policy_onnx_error(const std::string& bundle) {
  const policy::PolicyRunConfig config = policy::policy_run_config_from_json(
      load_json_file(bundle + "/policy/config.json"), "policy config");
  const models::ActOptions& o = config.model;
  policy::ActPolicyModule module(o);
  models::load_module_state(*module, models::load_named_tensors(bundle + "/policy/weights.pt"),
                            "weights");
  module->eval();
  auto generator = at::detail::createCPUGenerator(11);
  const auto randn = [&](std::vector<int64_t> shape) {
    shape.insert(shape.begin(), kBatch);
    return torch::randn(shape, generator);
  };
  models::ActInputs in;
  models::NamedTensors feeds;
  feeds["qpos"] = in.qpos = randn({o.qpos_dim});
  feeds["image_global"] = randn({3, o.image_height, o.image_width});
  in.images = feeds["image_global"].unsqueeze(1);
  if (o.sa_sensors > 0) {
    feeds["qvel"] = in.qvel = randn({o.qvel_dim});
    feeds["sa"] = in.sa = randn({o.sa_sensors, o.sa_channels, o.sa_height, o.sa_width});
    feeds["affordance"] = in.affordance = randn({3}).softmax(1);
  }
  const Json inputs =
      load_json_file(bundle + "/manifest.json")["models"]["policy"]["onnx"]["inputs"];
  EXPECT_EQ(inputs.size(), feeds.size()) << inputs.dump();
  torch::NoGradGuard no_grad;
  const torch::Tensor expected = module->model->forward(in).actions;
  test::TempDir scratch;
  return max_abs_error(onnx_runtime(bundle + "/policy.onnx", feeds, "actions", scratch), expected);
}

void expect_onnx_checker_passes(const std::string& bundle) {
  const auto checked = test::run_command(
      "/usr/bin/python3 -c \"import onnx, sys; [onnx.checker.check_model(onnx.load(f), "
      "full_check=True) for f in sys.argv[1:]]\" " +
      bundle + "/policy.onnx " + bundle + "/estimator.onnx");
  EXPECT_EQ(checked.exit_code, 0) << checked.err;
}

TEST_F(OnnxExport, ActAndCactPoliciesMatchOnnxRuntime) {
  CRAFT_REQUIRE_PYTHON("torch onnx");
  for (const char* policy : {"act", "cact"}) {
    const std::string bundle =
        export_bundle("cwt_cnn", policy, "--onnx", std::string(policy) + "_b");
    const Json manifest = load_json_file(bundle + "/manifest.json");
    const Json& onnx = manifest["models"]["policy"]["onnx"];
    EXPECT_TRUE(manifest["files"].contains("policy.onnx")) << manifest["files"].dump();
    EXPECT_LE(onnx["mirror_max_abs_err"].get<double>(), kParityTolerance);
    EXPECT_EQ(onnx["outputs"][0]["name"], "actions");
    EXPECT_EQ(onnx["outputs"][0]["shape"], Json({-1, 5, 16}));
    EXPECT_EQ(onnx["inputs"][0]["name"], "qpos");
    EXPECT_EQ(onnx["inputs"][0]["mean"].size(), 16u) << onnx.dump();
    EXPECT_EQ(onnx["inputs"].back()["name"], "image_global");
    EXPECT_EQ(onnx["inputs"].back()["resize_to"], Json({32, 32}));
    EXPECT_EQ(onnx["outputs"][0]["std"].size(), 16u) << onnx.dump();
    const double err = policy_onnx_error(bundle);
    std::cout << policy << " policy: ONNX Runtime vs C++ max abs error " << err << "\n";
    EXPECT_LE(err, kParityTolerance) << policy;
    expect_onnx_checker_passes(bundle);
  }
}

TEST_F(OnnxExport, ActInTheReferenceLayoutMatchesOnnxRuntime) {
  CRAFT_REQUIRE_PYTHON("torch onnx");
  // configs/act_reference.json's layout (4 encoder and 4 VAE-encoder layers, 8 heads, a 32-dim
  // latent, 100 queries, one decoder layer) on this data's camera and joints, narrower (d_model
  // 64 of 512) and on a 60 x 80 image of 480 x 640, whose 2 x 3 feature map is not square
  // either: the export path of the 51.6 M network with its ResNet18 whole and its transformer
  // narrower, trained for one step (the weights only need to be the checkpoint's).
  const auto r = test::run_craft(
      "-q train --config " + std::string(CRAFT_SOURCE_DIR) + "/configs/act_reference.json" +
      " --data " + root_->file("data") + " --out " + root_->file("act_reference") +
      " --set 'model.cameras=[\"global\"]' --set model.qpos_dim=16 --set model.action_dim=16"
      " --set model.d_model=64 --set model.dim_feedforward=128 --set model.image_height=60"
      " --set model.image_width=80 --set train.steps=1 --set train.batch_size=1"
      " --set train.eval_every=1 --set train.log_every=1 --set compute.threads=2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bundle = export_bundle("cwt_cnn", "act_reference", "--onnx", "reference_b");
  const Json onnx = load_json_file(bundle + "/manifest.json")["models"]["policy"]["onnx"];
  EXPECT_EQ(onnx["outputs"][0]["shape"], Json({-1, 100, 16}));
  EXPECT_EQ(onnx["inputs"].back()["resize_to"], Json({60, 80}));
  const double err = policy_onnx_error(bundle);
  std::cout << "act_reference layout: ONNX Runtime vs C++ max abs error " << err << "\n";
  EXPECT_LE(err, kParityTolerance);
  expect_onnx_checker_passes(bundle);
}

TEST_F(OnnxExport, ATamperedOnnxFileIsRefusedByItsChecksum) {
  CRAFT_REQUIRE_PYTHON("torch onnx");
  const std::string bundle = export_bundle("seq_mlp", "scripted", "--onnx", "tampered");
  {
    std::fstream f(bundle + "/estimator.onnx", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x7f');
  }
  std::unique_ptr<Runtime> rt;
  const Status s = Runtime::load(bundle, {}, &rt);
  EXPECT_EQ(s.code, StatusCode::kCorrupt) << s.message;
  EXPECT_NE(s.message.find("estimator.onnx"), std::string::npos) << s.message;
}

TEST_F(OnnxExport, AnOnnxOnlyBundleHasNoLibtorchWeightsAndTheRuntimeSaysSo) {
  CRAFT_REQUIRE_PYTHON("torch onnx");
  const std::string bundle = export_bundle("cwt_cnn", "cact", "--onnx-only", "onnx_only");
  const Json manifest = load_json_file(bundle + "/manifest.json");
  EXPECT_EQ(manifest["backends"], Json({"onnx"}));
  for (const char* file : {"estimator/weights.pt", "policy/weights.pt"}) {
    EXPECT_FALSE(manifest["files"].contains(file)) << manifest["files"].dump();
    EXPECT_FALSE(fs::exists(bundle + "/" + file)) << file;
  }
  EXPECT_FALSE(fs::exists(bundle + "/.onnx")) << "the export's scratch folder is removed";
  EXPECT_EQ(manifest["models"]["policy"]["weights"], "");
  EXPECT_EQ(manifest["models"]["estimator"]["tensors"], Json::object());
  std::unique_ptr<Runtime> rt;
  const Status s = Runtime::load(bundle, {}, &rt);
  EXPECT_EQ(s.code, StatusCode::kNotImplemented) << s.message;
  EXPECT_NE(s.message.find("not implemented yet"), std::string::npos) << s.message;
  const auto replay = test::run_command(std::string(CRAFT_REPLAY_PATH) + " " + bundle + " " +
                                        root_->file("data/episode_0.hdf5"));
  EXPECT_EQ(replay.exit_code, 2) << replay.out << replay.err;
  Json edited = manifest;  // backends is a list; a hand-edited manifest is refused, not guessed
  edited["backends"] = "libtorch";
  write_json_atomic(bundle + "/manifest.json", edited);
  const Status corrupt = Runtime::load(bundle, {}, &rt);
  EXPECT_EQ(corrupt.code, StatusCode::kCorrupt) << corrupt.message;
  EXPECT_NE(corrupt.message.find("backends: expected an array of strings, found \"libtorch\""),
            std::string::npos)
      << corrupt.message;
  const auto both = test::run_craft("export --estimator " + root_->file("cwt_cnn") +
                                    " --onnx --onnx-only --out " + root_->file("both"));
  EXPECT_EQ(both.exit_code, 2) << both.err;
}

TEST_F(OnnxExport, AnExporterThatCannotRunIsNamedAndLeavesNoBundle) {
  for (const char* python : {"/nonexistent/python3", "/bin/false"}) {
    ::setenv("CRAFT_PYTHON", python, 1);  // the craft child inherits it
    const auto r = test::run_craft("export --estimator " + root_->file("seq_mlp") +
                                   " --onnx --out " + root_->file("no_bundle"));
    ::unsetenv("CRAFT_PYTHON");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(python), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(root_->file("no_bundle"))) << python;
  }
}

}  // namespace
}  // namespace craft::runtime
