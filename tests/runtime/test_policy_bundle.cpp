// Learned-policy bundles: a tiny CACT(SA+RA) with relative actions and an estimator trained here,
// exported together; the runtime's actions equal the offline policy's on the same inputs (also
// with the chunk prefetched in the background), missing camera frames hold the command, SA
// settings that differ from the estimator's are refused at export, `craft export --set` changes
// inference settings only, craft_runtime_replay paces a recorded episode at the control rate, an
// export warns when its filter is not the one a policy trained on the estimator's z learned, and
// the bundle drives the simulator through `craft rollout --bundle`.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>

#include "core/config.h"
#include "core/fs.h"
#include "craft/runtime.h"
#include "estimator/estimator_config.h"
#include "estimator_fixtures.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"
#include "policy_fixtures.h"
#include "signals/tactile.h"
#include "test_util.h"
#include "train/trainer.h"

namespace craft::runtime {
namespace {

Json tiny_policy_config(const Json& tactile) {
  Json config{{"kind", "policy"},
              {"model",
               {{"type", "act"},
                {"cameras", {"global"}},
                {"image_height", 32},
                {"image_width", 32},
                {"image_crops", {{"global", {0.25, 0.0, 1.0, 0.75}}}},
                {"qpos_dim", 16},
                {"qvel_dim", 16},
                {"action_dim", 16},
                {"sa_sensors", 2},
                {"sa_height", 32},
                {"sa_width", 32},
                {"affordance_token", true},
                {"chunk_size", 5},
                {"d_model", 32},
                {"dim_feedforward", 64},
                {"nheads", 2},
                {"enc_layers", 1},
                {"vae_enc_layers", 1},
                {"dec_layers", 1},
                {"latent_dim", 4}}},
              {"policy",
               {{"n_action_steps", 1}, {"temporal_ensemble", true}, {"action_frame", "relative"}}},
              {"data", {{"tactile", tactile}}}};
  config.update(policy_fixtures::four_step_training());
  return config;
}

class PolicyBundle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new test::TempDir();
    // 5 per torque setting: the stratified 8:2 split holds out one of each.
    const std::string data = test::write_episodes(root_->file("data"), 10, 60, true);
    write_file_atomic(root_->file("recovery.json"), R"({"format": "craft-recovery-trajectory",
      "version": 2, "control_rate_hz": 50, "joints": ["left_j1", "left_j2"],
      "waypoints": [[0.5, 0.5], [0.4, 0.5], [0.3, 0.5]]})");
    const std::string estimator = test::write_paper_estimator_config(root_->file("estimator.json"));
    auto r = test::run_craft("-q --threads 1 train --config " + estimator + " --data " + data +
                             " --out " + root_->file("estimator") +
                             " --set train.epochs=1 --set data.windows_per_class=8" +
                             test::kOnlyFailureAfterTheHistory);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    write_json_atomic(root_->file("policy.json"), tiny_policy_config(Json::object()));
    r = test::run_craft("-q train --config " + root_->file("policy.json") + " --data " + data +
                        " --out " + root_->file("policy"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The runtime's actions are compared with the offline policy's: no safety limits between.
    r = test::run_craft("export --estimator " + root_->file("estimator") + " --policy " +
                        root_->file("policy") + " --set safety.enabled=false --out " +
                        root_->file("bundle"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete root_; }
  static test::TempDir* root_;
};

test::TempDir* PolicyBundle::root_ = nullptr;

TEST_F(PolicyBundle, ManifestDescribesThePolicy) {
  const Json manifest = load_json_file(root_->file("bundle/manifest.json"));
  const Json& policy = manifest["models"]["policy"];
  EXPECT_EQ(policy["type"], "act");
  EXPECT_EQ(policy["cameras"], Json::array({"global"}));
  EXPECT_EQ(policy["chunk_size"], 5);
  EXPECT_TRUE(policy["temporal_ensemble"].get<bool>());
  EXPECT_EQ(policy["action_frame"], "relative");
  const Json crop = Json::array({0.25, 0.0, 1.0, 0.75});
  EXPECT_EQ(policy["inputs"][0]["crop"], crop) << policy["inputs"].dump();
  EXPECT_EQ(load_json_file(root_->file("bundle/policy/config.json"))["model"]["image_crops"],
            Json({{"global", crop}}));
  EXPECT_GT(policy["num_params"].get<int64_t>(), 0);
  EXPECT_TRUE(policy["tensors"].contains("normalizer.action_mean"));
  EXPECT_TRUE(manifest["files"].contains("policy/weights.pt")) << manifest["files"].dump();
  EXPECT_TRUE(manifest["files"].contains("policy/config.json")) << manifest["files"].dump();
}

/// Step t of a recorded episode as the runtime gets it, with the joints at `qpos` and one frame.
Observation observation_at(const Episode& ep, const std::vector<int64_t>& ends, int64_t t,
                           const float* qpos, const CameraImage& image) {
  const int64_t first = t == 0 ? 0 : ends[t - 1];
  Observation obs;
  obs.time_s = (t + 1) / 50.0;
  obs.qpos = qpos;
  obs.qvel = ep.qvel.row(t);
  obs.tactile = ep.tactile.data.data() + first * 10;
  obs.tactile_samples = ends[t] - first;
  obs.images = &image;
  obs.num_images = 1;
  return obs;
}

/// The action the offline policy gives at step t for the runtime's inputs `in`.
using OfflineAction =
    std::function<torch::Tensor(policy::ActPolicy&, const policy::PolicyObservation&, int64_t)>;

/// Steps the runtime on `bundle` through episode_1 and, beside it, the offline policy as
/// trained (the bundle's policy settings, the training checkpoint, the transform's SA images
/// from the same samples); returns the largest difference between their actions.
double max_error_against_offline(const std::string& bundle, const std::string& checkpoint,
                                 const std::string& episode, const OfflineAction& offline_action) {
  std::unique_ptr<Runtime> rt;
  const Status s = Runtime::load(bundle, {}, &rt);
  EXPECT_TRUE(s.ok()) << s.message;
  if (!s.ok()) return std::numeric_limits<double>::infinity();
  EXPECT_EQ(rt->info().policy, "act");
  EXPECT_EQ(rt->info().cameras, std::vector<std::string>{"global"});

  const policy::PolicyRunConfig config = policy::policy_run_config_from_json(
      load_json_file(bundle + "/policy/config.json"), "policy config");
  policy::ActPolicy offline(config.model, config.policy);
  models::load_checkpoint_weights(*offline.module(), checkpoint);
  offline.module()->eval();
  offline.reset();
  const estimator::EstimatorConfig estimator = estimator::estimator_config_from_json(
      load_json_file(bundle + "/estimator/config.json"), "estimator");
  signals::TactileStream stream(estimator.signals, 1000.0);
  signals::TactileStepOutput features;

  const Episode ep = datasets::read_episode(episode);
  const auto ends = tactile_step_ends(ep);
  const NdArray<uint8_t>& frames = ep.images.at("global");
  StepResult result = rt->make_result();
  double max_error = 0.0;
  for (int64_t t = 0; t < ep.num_steps(); ++t) {
    CameraImage image{frames.row(t), frames.dim(1), frames.dim(2)};
    const Observation obs = observation_at(ep, ends, t, ep.qpos.row(t), image);
    const Status stepped = rt->step(obs, &result);
    EXPECT_TRUE(stepped.ok()) << stepped.message;
    EXPECT_EQ(result.flags & kHeld, 0u) << "t=" << t;
    if (!stepped.ok() || (result.flags & kHeld)) return std::numeric_limits<double>::infinity();
    EXPECT_GT(result.policy_ms, 0.0);

    stream.push(obs.tactile, obs.tactile_samples);
    stream.outputs(features);
    policy::PolicyObservation in;
    in.images = {torch::from_blob(const_cast<uint8_t*>(frames.row(t)),
                                  {frames.dim(1), frames.dim(2), 3}, torch::kUInt8)};
    in.qpos = torch::from_blob(const_cast<float*>(ep.qpos.row(t)), {16});
    in.qvel = torch::from_blob(const_cast<float*>(ep.qvel.row(t)), {16});
    in.sa = torch::from_blob(features.sa_images.data.data(), features.sa_images.shape);
    in.affordance = torch::zeros({3});
    in.affordance[result.z] = 1.0f;
    torch::NoGradGuard no_grad;
    const torch::Tensor want = offline_action(offline, in, t);
    for (int64_t j = 0; j < 16; ++j) {
      max_error = std::max(max_error, std::abs(static_cast<double>(want[j].item<float>()) -
                                               result.action[static_cast<size_t>(j)]));
    }
  }
  return max_error;
}

TEST_F(PolicyBundle, StepMatchesTheOfflinePolicy) {
  EXPECT_LT(
      max_error_against_offline(root_->file("bundle"), root_->file("policy/best.pt"),
                                root_->file("data") + "/episode_1.hdf5",
                                [](policy::ActPolicy& offline, const policy::PolicyObservation& in,
                                   int64_t) { return offline.select_action(in); }),
      1e-5);
}

// With a background prefetch, step t >= n executes the chunk predicted at step b n - p
// (b = t / n) at index t - (b n - p): the offline policy's synchronous chunks give the truth.
TEST_F(PolicyBundle, PrefetchedStepsExecuteTheChunkOfTheirQueryStep) {
  const int64_t n = 3, p = 2;
  auto r = test::run_craft("export --estimator " + root_->file("estimator") + " --policy " +
                           root_->file("policy") +
                           " --set safety.enabled=false --set policy.temporal_ensemble=false --set "
                           "policy.n_action_steps=" +
                           std::to_string(n) + " --set policy.prefetch_steps=" + std::to_string(p) +
                           " --out " + root_->file("prefetch_bundle"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json manifest = load_json_file(root_->file("prefetch_bundle/manifest.json"));
  EXPECT_EQ(manifest["models"]["policy"]["prefetch_steps"], p);
  std::vector<torch::Tensor> chunks;
  EXPECT_LT(max_error_against_offline(
                root_->file("prefetch_bundle"), root_->file("policy/best.pt"),
                root_->file("data") + "/episode_1.hdf5",
                [&](policy::ActPolicy& offline, const policy::PolicyObservation& in, int64_t t) {
                  chunks.push_back(offline.predict_chunk(in));
                  const int64_t query = t < n ? 0 : t / n * n - p;
                  return chunks[static_cast<size_t>(query)][t - query];
                }),
            1e-5);
  EXPECT_GT(chunks.size(), static_cast<size_t>(2 * n));
}

// With hold_first_query, steps 0..p-1 command step 0's qpos while the first query runs in the
// background, and its chunk runs from index 0 at step p; the later chunks are prefetched.
TEST_F(PolicyBundle, HeldFirstQueryCommandsTheStartPoseThenItsChunk) {
  const int64_t n = 3, p = 2;
  auto r = test::run_craft(
      "export --estimator " + root_->file("estimator") + " --policy " + root_->file("policy") +
      " --set safety.enabled=false --set policy.temporal_ensemble=false --set "
      "policy.n_action_steps=" +
      std::to_string(n) + " --set policy.prefetch_steps=" + std::to_string(p) +
      " --set policy.hold_first_query=true --out " + root_->file("hold_bundle"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json manifest = load_json_file(root_->file("hold_bundle/manifest.json"));
  EXPECT_EQ(manifest["models"]["policy"]["hold_first_query"], true);
  std::vector<torch::Tensor> chunks;
  torch::Tensor start_pose;
  EXPECT_LT(max_error_against_offline(
                root_->file("hold_bundle"), root_->file("policy/best.pt"),
                root_->file("data") + "/episode_1.hdf5",
                [&](policy::ActPolicy& offline, const policy::PolicyObservation& in, int64_t t) {
                  chunks.push_back(offline.predict_chunk(in));
                  if (t == 0) start_pose = in.qpos.clone();
                  if (t < p) return start_pose;
                  const int64_t query = (t - p) / n * n;
                  return chunks[static_cast<size_t>(query)][query == 0 ? t - p : t - query];
                }),
            1e-5);
  EXPECT_GT(chunks.size(), static_cast<size_t>(2 * n));
}

// craft_runtime_replay, the example of a robot integration, paced at the control rate as a
// robot's loop is: the replay takes at least one control period a step, and reports the policy.
TEST_F(PolicyBundle, ReplayPacesTheStepsAtTheControlRate) {
  const std::string episode = root_->file("data") + "/episode_1.hdf5";
  const int64_t steps = datasets::read_episode(episode).num_steps();
  const auto start = std::chrono::steady_clock::now();
  auto r = test::run_command(std::string(CRAFT_REPLAY_PATH) + " " + root_->file("bundle") + " " +
                             episode + " --realtime");
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(steps) + " steps through"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("policy act, 1 thread, paced at 50 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("policy vs recorded action"), std::string::npos) << r.out;
  EXPECT_GE(wall_s, static_cast<double>(steps) / 50.0);
  r = test::run_command(std::string(CRAFT_REPLAY_PATH) + " " + root_->file("bundle") + " " +
                        episode + " --paced");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown option --paced"), std::string::npos) << r.err;
}

TEST_F(PolicyBundle, MissingCameraFrameHoldsTheCommand) {
  std::unique_ptr<Runtime> rt;
  ASSERT_TRUE(Runtime::load(root_->file("bundle"), {}, &rt).ok());
  StepResult r = rt->make_result();
  std::vector<float> qpos(16, 0.1f), qvel(16, 0.0f), tactile(20 * 10, 40.0f);
  std::vector<uint8_t> pixels(24 * 32 * 3, 128);
  CameraImage image{pixels.data(), 24, 32};
  Observation obs;
  obs.qpos = qpos.data();
  obs.qvel = qvel.data();
  obs.tactile = tactile.data();
  obs.tactile_samples = 20;
  obs.images = &image;
  obs.num_images = 1;
  obs.time_s = 0.02;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_EQ(r.flags & kHeld, 0u);
  const std::vector<float> commanded = r.action;

  obs.num_images = 0;
  obs.time_s = 0.04;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_TRUE(r.flags & kImageMissing);
  EXPECT_TRUE(r.flags & kHeld);
  EXPECT_EQ(r.action, commanded);
}

TEST_F(PolicyBundle, OtherSaSettingsThanTheEstimatorsAreRefused) {
  write_json_atomic(root_->file("policy_sa16.json"),
                    tiny_policy_config({{"sa_height", 16}, {"sa_width", 16}}));
  Json config = load_json_file(root_->file("policy_sa16.json"));
  config["model"]["sa_height"] = 16;
  config["model"]["sa_width"] = 16;
  write_json_atomic(root_->file("policy_sa16.json"), config);
  auto r = test::run_craft("-q train --config " + root_->file("policy_sa16.json") + " --data " +
                           root_->file("data") + " --out " + root_->file("policy16"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_craft("export --estimator " + root_->file("estimator") + " --policy " +
                      root_->file("policy16") + " --out " + root_->file("bundle16"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("data.tactile.sa_height"), std::string::npos) << r.err;
  EXPECT_FALSE(path_exists(root_->file("bundle16")));
}

TEST_F(PolicyBundle, ExportSetChangesInferenceSettingsOnly) {
  const std::string base =
      "export --estimator " + root_->file("estimator") + " --policy " + root_->file("policy");
  auto r = test::run_craft(base +
                           " --set online.duration_ms=400 --set policy.temporal_ensemble=false"
                           " --set policy.n_action_steps=3 --out " +
                           root_->file("bundle_set"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json manifest = load_json_file(root_->file("bundle_set/manifest.json"));
  EXPECT_EQ(manifest["filter"]["duration_ms"], 400.0);
  EXPECT_FALSE(manifest["models"]["policy"]["temporal_ensemble"].get<bool>());
  EXPECT_EQ(manifest["models"]["policy"]["n_action_steps"], 3);
  EXPECT_EQ(manifest["source"]["overrides"].size(), 3u) << manifest["source"].dump();
  const Json policy = load_json_file(root_->file("bundle_set/policy/config.json"));
  EXPECT_EQ(policy["policy"]["n_action_steps"], 3);
  EXPECT_EQ(policy["model"], load_json_file(root_->file("policy/config.json"))["model"]);
  EXPECT_EQ(
      load_json_file(root_->file("bundle_set/estimator/config.json"))["online"]["duration_ms"],
      400.0);
  std::unique_ptr<Runtime> rt;
  const Status s = Runtime::load(root_->file("bundle_set"), {}, &rt);
  EXPECT_TRUE(s.ok()) << s.message;

  // Training settings, a policy setting without a learned policy, and a bad value are refused
  // before anything is written.
  r = test::run_craft(base + " --set model.d_model=64 --out " + root_->file("bundle_model"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("found 'model.d_model'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("online.duration_ms"), std::string::npos) << r.err;
  EXPECT_FALSE(path_exists(root_->file("bundle_model")));
  r = test::run_craft("export --estimator " + root_->file("estimator") +
                      " --set policy.n_action_steps=3 --out " + root_->file("bundle_scripted"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("found policy \"scripted\""), std::string::npos) << r.err;
  EXPECT_FALSE(path_exists(root_->file("bundle_scripted")));
  r = test::run_craft(base + " --set online.duration_ms=1 --set online.duration_ms=2 --out " +
                      root_->file("bundle_twice"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("found 'online.duration_ms' twice"), std::string::npos) << r.err;
  r = test::run_craft(base + " --set online.duration_ms=1e999 --out " + root_->file("bundle_inf"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("found '1e999'"), std::string::npos) << r.err;
  // Values are checked by training's validation (exit 1, as in craft train), on both configs.
  r = test::run_craft(base + " --set online.duration_ms=-5 --out " + root_->file("bundle_bad"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("with overrides online.duration_ms=-5: online.duration_ms: expected >= 0"),
            std::string::npos)
      << r.err;
  r = test::run_craft(base +
                      " --set policy.temporal_ensemble=false --set policy.n_action_steps=99"
                      " --out " +
                      root_->file("bundle_bad"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("with overrides policy.temporal_ensemble=false, policy.n_action_steps=99: "
                       "policy.n_action_steps: expected in [0, "),
            std::string::npos)
      << r.err;
  for (const auto& entry : std::filesystem::directory_iterator(root_->path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind("bundle_", 0) != 0 || name == "bundle_set") << name;
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name;
  }
}

// A policy trained on the estimator's filtered z (data.affordance_from "estimator") says so in
// the manifest, and an export that feeds it another filter warns instead of passing silently.
TEST_F(PolicyBundle, ExportWarnsWhenTheFilterDiffersFromTraining) {
  Json config = tiny_policy_config(Json::object());
  config["data"]["affordance_from"] = "estimator";
  config["data"]["estimator"] = root_->file("estimator");
  config["data"]["estimator_online"] = {{"duration_ms", 400.0}};
  write_json_atomic(root_->file("policy_z.json"), config);
  auto r = test::run_craft("-q train --config " + root_->file("policy_z.json") + " --data " +
                           root_->file("data") + " --out " + root_->file("policy_z"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json run = load_json_file(root_->file("policy_z/run.json"));
  EXPECT_EQ(run["affordance"]["filter"]["duration_ms"], 400.0) << run.dump();
  EXPECT_EQ(run["affordance"]["filter"]["ema_alpha"], 0.3);  // configs/estimator_cwt_cnn.json

  const std::string exp = "export --estimator " + root_->file("estimator") + " --policy " +
                          root_->file("policy_z") + " --out ";
  r = test::run_craft(exp + root_->file("bundle_z") + " --set online.duration_ms=400");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const Json manifest = load_json_file(root_->file("bundle_z/manifest.json"));
  const Json& inputs = manifest["models"]["policy"]["inputs"];
  bool saw_affordance = false;
  for (const Json& input : inputs) {
    if (input["name"] != "affordance") continue;
    saw_affordance = true;
    EXPECT_EQ(input["trained_on"], "estimator") << input.dump();
  }
  EXPECT_TRUE(saw_affordance) << inputs.dump();

  r = test::run_craft(exp + root_->file("bundle_z120"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + root_->file("policy_z") + " trained on z from " +
                       root_->file("estimator") + " with filter"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("\"duration_ms\":120.0"), std::string::npos) << r.err;
}

/// The policy bundle exported with the default safety limits (and `set`), its network edited:
/// the actions' statistics shifted by `mean_shift` and scaled by `std_scale`, as a policy that
/// drifts (every chunk a little further) or jumps (far from step to step).
std::string edited_policy_bundle(const test::TempDir& root, const std::string& name,
                                 float mean_shift, float std_scale, const std::string& set = "") {
  const std::string bundle = root.file(name);
  const auto r = test::run_craft("export --estimator " + root.file("estimator") + " --policy " +
                                 root.file("policy") + " --recovery " + root.file("recovery.json") +
                                 set + " --out " + bundle);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string weights = bundle + "/policy/weights.pt";
  models::NamedTensors tensors = models::load_named_tensors(weights);
  tensors.at("normalizer.action_mean") += mean_shift;
  tensors.at("normalizer.action_std") *= std_scale;
  models::save_named_tensors(weights, tensors);
  test::rewrite_manifest(bundle, load_json_file(bundle + "/manifest.json"));
  return bundle;
}

/// Steps `bundle` over episode_1's camera and tactile streams; with `servo` the joints follow
/// each command at once (qpos = the last command), else they are the recorded ones.
std::vector<StepResult> step_over_episode(const std::string& bundle, const std::string& episode,
                                          bool servo) {
  std::unique_ptr<Runtime> rt;
  const Status loaded = Runtime::load(bundle, {}, &rt);
  EXPECT_TRUE(loaded.ok()) << loaded.message;
  if (!loaded.ok()) return {};
  const Episode ep = datasets::read_episode(episode);
  const auto ends = tactile_step_ends(ep);
  const NdArray<uint8_t>& frames = ep.images.at("global");
  std::vector<float> qpos(ep.qpos.row(0), ep.qpos.row(0) + 16);
  std::vector<StepResult> results;
  StepResult result = rt->make_result();
  for (int64_t t = 0; t < ep.num_steps(); ++t) {
    if (!servo) qpos.assign(ep.qpos.row(t), ep.qpos.row(t) + 16);
    CameraImage image{frames.row(t), frames.dim(1), frames.dim(2)};
    const Status stepped = rt->step(observation_at(ep, ends, t, qpos.data(), image), &result);
    EXPECT_TRUE(stepped.ok()) << stepped.message;
    results.push_back(result);
    if (servo) qpos = result.action;
  }
  return results;
}

/// Every command within the manifest's bounds and its largest step from the one before (from
/// the first qpos for the first); the steps at which `flag` was set.
std::vector<size_t> check_within_limits(const std::string& bundle,
                                        const std::vector<StepResult>& results,
                                        const std::vector<float>& start, uint32_t flag) {
  const Json joints = load_json_file(bundle + "/manifest.json")["safety"]["joints"];
  EXPECT_EQ(joints.size(), 16u);
  std::vector<float> previous = start;
  std::vector<size_t> flagged;
  for (size_t k = 0; k < results.size(); ++k) {
    for (size_t j = 0; j < joints.size(); ++j) {
      const double a = results[k].action[j];
      EXPECT_GE(a, joints[j]["lower"].get<double>() - 1e-5) << "step " << k << " joint " << j;
      EXPECT_LE(a, joints[j]["upper"].get<double>() + 1e-5) << "step " << k << " joint " << j;
      EXPECT_LE(std::abs(a - previous[j]), joints[j]["max_step"].get<double>() + 1e-5)
          << "step " << k << " joint " << j;
    }
    if (results[k].flags & flag) flagged.push_back(k);
    previous = results[k].action;
  }
  return flagged;
}

// A policy whose chunks drift a little further each query leaves the bounds in closed loop; the
// runtime sees it in the planned chunk first, then clamps each command at the bound.
TEST_F(PolicyBundle, ADriftingPolicyIsClampedAtTheBoundsAndSeenAhead) {
  const std::string episode = root_->file("data") + "/episode_1.hdf5";
  const Episode ep = datasets::read_episode(episode);
  const std::vector<float> start(ep.qpos.row(0), ep.qpos.row(0) + 16);
  const std::string drifting = edited_policy_bundle(*root_, "drifting", 0.05f, 1.0f);
  const auto results = step_over_episode(drifting, episode, /*servo=*/true);
  ASSERT_EQ(results.size(), 60u);
  const auto limited = check_within_limits(drifting, results, start, kSafetyLimited);
  const auto unsafe = check_within_limits(drifting, results, start, kUnsafePlan);
  ASSERT_FALSE(limited.empty()) << "the drift never reached a bound";
  ASSERT_FALSE(unsafe.empty());
  EXPECT_LT(unsafe.front(), limited.front()) << "the plan shows the drift before a command does";
  // Without the limits the same network leaves the bounds: the limits did the clamping.
  const std::string unlimited = edited_policy_bundle(*root_, "drifting_unlimited", 0.05f, 1.0f,
                                                     " --set safety.enabled=false");
  const auto free = step_over_episode(unlimited, episode, /*servo=*/true);
  const Json joints = load_json_file(drifting + "/manifest.json")["safety"]["joints"];
  double furthest = 0.0;
  for (size_t j = 0; j < 16; ++j) {
    furthest = std::max(furthest, free.back().action[j] - joints[j]["upper"].get<double>());
  }
  EXPECT_GT(furthest, 0.1);
}

// A policy whose commands swing far from step to step is rate-limited, or held with "hold".
TEST_F(PolicyBundle, AJumpingPolicyIsRateLimitedOrHeld) {
  const std::string episode = root_->file("data") + "/episode_1.hdf5";
  const Episode ep = datasets::read_episode(episode);
  const std::vector<float> start(ep.qpos.row(0), ep.qpos.row(0) + 16);
  const std::string jumping = edited_policy_bundle(*root_, "jumping", 0.0f, 50.0f);
  const auto clamped = step_over_episode(jumping, episode, /*servo=*/false);
  EXPECT_GT(check_within_limits(jumping, clamped, start, kSafetyLimited).size(), 10u);
  const std::string holding =
      edited_policy_bundle(*root_, "jumping_held", 0.0f, 50.0f, " --set safety.on_violation=hold");
  std::unique_ptr<Runtime> rt;
  ASSERT_TRUE(Runtime::load(holding, {}, &rt).ok());
  EXPECT_EQ(rt->info().safety, "hold");
  const auto held = step_over_episode(holding, episode, /*servo=*/false);
  const auto limited = check_within_limits(holding, held, start, kSafetyLimited);
  ASSERT_FALSE(limited.empty());
  for (const size_t k : limited) {
    EXPECT_EQ(held[k].action, k == 0 ? start : held[k - 1].action) << "step " << k;
  }
}

TEST_F(PolicyBundle, DrivesTheSimulatorThroughTheRuntime) {
  const auto r = test::run_craft("-q rollout --bundle " + root_->file("bundle") +
                                 " --rollouts 1 --max-duration 0.6 --out " + root_->file("sim"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json summary = load_json_file(root_->file("sim/summary.json"));
  EXPECT_EQ(summary["policy"], "act");
  EXPECT_GE(summary["policy_latency_ms"]["steps"].get<int64_t>(), 25);
  EXPECT_GT(summary["policy_latency_ms"]["p50"].get<double>(), 0.0);
  EXPECT_LE(summary["perception_latency_ms"]["p50"].get<double>(),
            summary["latency_ms"]["p50"].get<double>());
  const auto scripted = test::run_craft("rollout --bundle " + root_->file("bundle") +
                                        " --policy scripted --out " + root_->file("sim2"));
  EXPECT_EQ(scripted.exit_code, 2) << scripted.err;
}

}  // namespace
}  // namespace craft::runtime
