// Export and the robot runtime on a real (tiny) trained estimator: bundle round trip, refusal
// of tampered bundles, train/serve parity, the mode switch in the loop and bad-input handling.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "core/config.h"
#include "core/fs.h"
#include "craft/runtime.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "estimator_fixtures.h"
#include "export/export.h"
#include "models/state_dict.h"
#include "runtime/bundle.h"
#include "signals/tactile.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

namespace fs = std::filesystem;

/// One trained estimator run and its bundle, shared by the tests of this file (training is the
/// slow part).
class RuntimeBundle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new test::TempDir();
    // Class-dependent tones so the tiny network has something to see.
    const auto add_tones = [](Episode& ep) {
      const auto ends = tactile_step_ends(ep);
      for (int64_t t = 0, s = 0; t < ep.num_steps(); ++t) {
        const double f = 30.0 + 60.0 * ep.labels[t];
        for (; s < ends[t]; ++s) {
          for (int c = 0; c < 10; ++c) {
            ep.tactile.data[s * 10 + c] +=
                3.0f * static_cast<float>(std::sin(2 * M_PI * f * s / 1000.0));
          }
        }
      }
    };
    const std::string data = test::write_episodes(root_->file("data"), 5, 200, false, add_tones);
    std::ofstream(root_->file("recovery.json")) << R"({"format": "craft-recovery-trajectory",
      "version": 2, "control_rate_hz": 50,
      "joints": ["left_j1","left_j2","left_j3","left_j4","left_j5","left_j6","left_j7",
                 "left_gripper"],
      "waypoints": [[0,0,0,0,0,0,0,0.01],[0.1,0,0,0,0,0,0,0.01],[0.2,0,0,0,0,0,0,0.01],
                    [0.3,0,0,0,0,0,0,0.01]]})";
    const std::string config = test::write_paper_estimator_config(root_->file("estimator.json"));
    const auto train = test::run_craft("-q --threads 1 train --config " + config + " --data " +
                                       data + " --out " + root_->file("run") +
                                       " --set train.epochs=1 --set data.windows_per_class=8");
    ASSERT_EQ(train.exit_code, 0) << train.err;
    // The tests step it with commands of their own, far from the data's: no safety limits
    // (tests/runtime/test_safety.cpp has them).
    const auto exported = test::run_craft(
        "export --estimator " + root_->file("run") + " --recovery " + root_->file("recovery.json") +
        " --set safety.enabled=false --out " + root_->file("bundle"));
    ASSERT_EQ(exported.exit_code, 0) << exported.err;
  }
  static void TearDownTestSuite() { delete root_; }

  /// A copy of the bundle to tamper with.
  std::string copy_bundle() {
    const std::string copy = scratch_.file("bundle" + std::to_string(copies_++));
    fs::copy(root_->file("bundle"), copy, fs::copy_options::recursive);
    return copy;
  }

  static test::TempDir* root_;
  test::TempDir scratch_;
  int copies_ = 0;
};

test::TempDir* RuntimeBundle::root_ = nullptr;

TEST_F(RuntimeBundle, ManifestDescribesEverything) {
  const Json m = verify_bundle(root_->file("bundle"));
  EXPECT_EQ(m["models"]["estimator"]["type"], "cwt_cnn");
  EXPECT_EQ(m["format_version"], 2);
  EXPECT_EQ(m["io"]["robot"]["joint_names"].size(), 16u);
  EXPECT_EQ(m["io"]["robot"]["joint_names"][0], "left_j1") << "the simulator's, unnamed";
  EXPECT_EQ(m["io"]["robot"]["action_names"], m["io"]["robot"]["joint_names"]);
  EXPECT_EQ(m["io"]["robot"]["cameras"], Json::array());
  EXPECT_EQ(m["recovery"]["type"], "trajectory");
  EXPECT_EQ(m["safety"]["enabled"], false);
  EXPECT_EQ(m["io"]["tactile_rate_hz"], 1000.0);
  EXPECT_EQ(m["io"]["classes"], Json::parse(R"(["no-contact","success","failure"])"));
  EXPECT_TRUE(m["filter"].contains("ema_alpha"));
  EXPECT_EQ(m["files"].size(), 3u);
  EXPECT_EQ(m["library_version"], CRAFT_VERSION);
}

// tests/runtime/runtime_only.cpp includes craft/runtime.h and links craft_runtime alone: the
// robot's side of a bundle needs nothing else.
TEST_F(RuntimeBundle, AProgramLinkedWithTheRuntimeAloneStepsTheBundle) {
  const auto r =
      test::run_command(std::string(CRAFT_RUNTIME_ONLY_PATH) + " " + root_->file("bundle") + " 60");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(
      r.out.find("60 steps of " + root_->file("bundle") + " (estimator cwt_cnn, policy external)"),
      std::string::npos)
      << r.out;
}

TEST_F(RuntimeBundle, WeightsReadInPythonTorch) {
  CRAFT_REQUIRE_PYTHON("torch");
  const auto r = test::run_command(
      "/usr/bin/python3 -c \"import torch; d = torch.load('" + root_->file("bundle") +
      "/estimator/weights.pt'); print(len(d), sum(v.numel() for v in d.values()))\"");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const models::NamedTensors w =
      models::load_named_tensors(root_->file("bundle") + "/estimator/weights.pt");
  int64_t numel = 0;
  for (const auto& [name, t] : w) numel += t.numel();
  EXPECT_EQ(r.out, std::to_string(w.size()) + " " + std::to_string(numel) + "\n");
}

TEST_F(RuntimeBundle, TamperedMissingOrMismatchedBundlesAreRefused) {
  std::unique_ptr<Runtime> rt;
  {
    const std::string b = copy_bundle();
    std::fstream f(b + "/estimator/weights.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
    f.close();
    const Status s = Runtime::load(b, {}, &rt);
    EXPECT_EQ(s.code, StatusCode::kCorrupt) << s.message;
    EXPECT_NE(s.message.find("weights.pt: sha256: expected"), std::string::npos) << s.message;
  }
  {
    const std::string b = copy_bundle();
    fs::remove(b + "/recovery.json");
    const Status s = Runtime::load(b, {}, &rt);
    EXPECT_EQ(s.code, StatusCode::kNotFound) << s.message;
  }
  {
    // A manifest edited consistently (checksums recomputed) but whose tensor shapes lie.
    const std::string b = copy_bundle();
    Json m = load_json_file(b + "/manifest.json");
    auto& tensors = m["models"]["estimator"]["tensors"];
    const std::string first = tensors.begin().key();
    tensors[first] = Json::array({7, 7});
    test::rewrite_manifest(b, m);
    const Status s = Runtime::load(b, {}, &rt);
    EXPECT_EQ(s.code, StatusCode::kCorrupt) << s.message;
    EXPECT_NE(s.message.find(first + ": expected [7, 7]"), std::string::npos) << s.message;
  }
  {
    const Status s = Runtime::load(scratch_.file("nothing"), {}, &rt);
    EXPECT_FALSE(s.ok());
    EXPECT_FALSE(s.message.empty());
  }
}

TEST_F(RuntimeBundle, StepMatchesTheOfflineModel) {
  std::unique_ptr<Runtime> rt;
  const Status s = Runtime::load(root_->file("bundle"), {}, &rt);
  ASSERT_TRUE(s.ok()) << s.message;
  const Episode ep = datasets::read_episode(root_->file("data") + "/episode_1.hdf5");
  const auto ends = tactile_step_ends(ep);

  // Offline: the dataset path's transform and the exported weights.
  const std::string b = root_->file("bundle");
  const estimator::EstimatorConfig config =
      estimator::estimator_config_from_json(load_json_file(b + "/estimator/config.json"), "config");
  const signals::TactileEpisodeTransform offline(ep, config.signals);
  const Json manifest = load_json_file(b + "/manifest.json");
  const auto shape = manifest["models"]["estimator"]["input"]["shape"].get<std::vector<int64_t>>();
  estimator::EstimatorNet net = estimator::make_estimator_net(config.model, shape);
  models::load_module_state(*net.module, models::load_named_tensors(b + "/estimator/weights.pt"),
                            "w");
  net.module->eval();

  StepResult result = rt->make_result();
  std::vector<float> nominal(16, 0.25f);
  double max_error = 0.0;
  int64_t compared = 0;
  for (int64_t t = 0; t < ep.num_steps(); ++t) {
    Observation obs;
    obs.time_s = (t + 1) / 50.0;
    obs.qpos = ep.qpos.row(t);
    obs.qvel = ep.qvel.row(t);
    const int64_t first = t == 0 ? 0 : ends[t - 1];
    obs.tactile = ep.tactile.data.data() + first * 10;
    obs.tactile_samples = ends[t] - first;
    obs.nominal_action = nominal.data();
    ASSERT_TRUE(rt->step(obs, &result).ok());
    if (result.flags & kWarmingUp) {
      EXPECT_EQ(result.z, 0) << "z holds no-contact until the window is full";
      continue;
    }
    if (t % 25 != 0) continue;
    ++compared;
    const signals::TactileStepOutput out = offline.step(t);
    std::vector<int64_t> batch = {1};
    batch.insert(batch.end(), shape.begin(), shape.end());
    torch::NoGradGuard no_grad;
    const torch::Tensor p = torch::softmax(
        net.forward(torch::from_blob(const_cast<float*>(out.scalograms.data.data()), batch)), 1);
    for (int k = 0; k < 3; ++k) {
      max_error = std::max(max_error, std::abs(static_cast<double>(p[0][k].item<float>()) -
                                               result.z_probabilities[static_cast<size_t>(k)]));
    }
  }
  EXPECT_GE(compared, 4);
  EXPECT_LT(max_error, 1e-5);
}

TEST_F(RuntimeBundle, BadInputsHoldAndAreReported) {
  std::unique_ptr<Runtime> rt;
  ASSERT_TRUE(Runtime::load(root_->file("bundle"), {}, &rt).ok());
  StepResult r = rt->make_result();
  std::vector<float> qpos(16, 0.1f), nominal(16, 0.5f), tactile(20 * 10, 40.0f);
  Observation obs;
  obs.qpos = qpos.data();
  obs.nominal_action = nominal.data();
  obs.tactile = tactile.data();
  obs.tactile_samples = 20;
  obs.time_s = 0.02;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_EQ(r.flags, kWarmingUp);
  EXPECT_FLOAT_EQ(r.action[3], 0.5f);

  nominal[3] = std::numeric_limits<float>::quiet_NaN();
  obs.time_s = 0.04;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_TRUE(r.flags & kNonFiniteInput);
  EXPECT_TRUE(r.flags & kHeld);
  EXPECT_FLOAT_EQ(r.action[3], 0.5f) << "holds the previous command";

  nominal[3] = 0.6f;
  tactile[7] = std::numeric_limits<float>::infinity();
  obs.time_s = 0.06;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_TRUE(r.flags & kTactileMissing);
  EXPECT_FALSE(r.flags & kHeld) << "a corrupt tactile packet does not stop the policy";

  obs.tactile_samples = 0;
  obs.time_s = 0.08;
  ASSERT_TRUE(rt->step(obs, &r).ok());
  EXPECT_TRUE(r.flags & kTactileMissing);

  Observation null_qpos;
  EXPECT_EQ(rt->step(null_qpos, &r).code, StatusCode::kInvalidArgument);
  StepResult wrong;
  EXPECT_EQ(rt->step(obs, &wrong).code, StatusCode::kInvalidArgument);
}

/// Steps a runtime through `steps` control steps of a live skin, channels 5-9 (sensor 1) frozen
/// from step `frozen_from` on; the nominal command is the step index.
struct FaultRun {
  std::vector<uint32_t> flags;
  std::vector<float> action0;
  std::vector<uint8_t> last_health;
};
FaultRun run_with_frozen_sensor(Runtime& rt, int steps, int frozen_from) {
  FaultRun run;
  StepResult r = rt.make_result();
  std::vector<float> qpos(16, 0.1f), nominal(16, 0.0f), tactile(20 * 10);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.6f);
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < 20; ++i) {
      for (int c = 0; c < 10; ++c) {
        // Frozen: the last reading before the fault, over and over.
        const bool frozen = k >= frozen_from && c >= 5;
        tactile[i * 10 + c] = frozen ? tactile[19 * 10 + c] : 50.0f + noise(rng);
      }
    }
    nominal[0] = static_cast<float>(k);
    Observation obs;
    obs.time_s = 0.02 * (k + 1);
    obs.qpos = qpos.data();
    obs.nominal_action = nominal.data();
    obs.tactile = tactile.data();
    obs.tactile_samples = 20;
    EXPECT_TRUE(rt.step(obs, &r).ok());
    run.flags.push_back(r.flags);
    run.action0.push_back(r.action[0]);
  }
  run.last_health = r.channel_health;
  return run;
}

std::unique_ptr<Runtime> load_bundle(const std::string& dir) {
  std::unique_ptr<Runtime> rt;
  const Status status = Runtime::load(dir, {}, &rt);
  EXPECT_TRUE(status.ok()) << status.message;
  return rt;
}

TEST_F(RuntimeBundle, FrozenSensorIsReportedPerChannelAndHeldByDefault) {
  std::unique_ptr<Runtime> rt = load_bundle(root_->file("bundle"));
  ASSERT_TRUE(rt);
  EXPECT_EQ(rt->info().on_sensor_fault, "hold");
  EXPECT_EQ(rt->info().tactile_channels, 10);
  EXPECT_EQ(rt->info().tactile_sample_shape, (std::vector<int64_t>{2, 5}));
  // Sensor 1 repeats step 29's last reading from step 30 on, 20 times a step: 100 repeats
  // (frozen_after_s at 1 kHz) by step 34.
  const FaultRun run = run_with_frozen_sensor(*rt, 45, 30);
  for (int k = 0; k < 45; ++k) {
    const bool frozen = k >= 34;
    EXPECT_EQ((run.flags[k] & kSensorFrozen) != 0, frozen) << k;
    EXPECT_EQ((run.flags[k] & kHeld) != 0, frozen) << k;
    // Held at the last command before the fault was flagged.
    EXPECT_FLOAT_EQ(run.action0[k], frozen ? 33.0f : static_cast<float>(k)) << k;
  }
  for (int c = 0; c < 10; ++c) EXPECT_EQ(run.last_health[c], c >= 5 ? kChannelFrozen : 0) << c;
}

TEST_F(RuntimeBundle, OnFaultIsABundleSetting) {
  const auto export_with = [&](const std::string& name, const std::string& set) {
    const auto r = test::run_craft("export --estimator " + root_->file("run") + " --recovery " +
                                   root_->file("recovery.json") + " --set safety.enabled=false" +
                                   " --set " + set + " --out " + scratch_.file(name));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return scratch_.file(name);
  };
  // continue: the external command passes through, flagged.
  std::unique_ptr<Runtime> rt =
      load_bundle(export_with("continue", "sensor_health.on_fault=continue"));
  ASSERT_TRUE(rt);
  FaultRun run = run_with_frozen_sensor(*rt, 45, 30);
  EXPECT_TRUE(run.flags[40] & kSensorFrozen);
  EXPECT_FALSE(run.flags[40] & kHeld);
  EXPECT_FLOAT_EQ(run.action0[40], 40.0f);
  // stop: held until reset(), even once the sensor is live again.
  rt = load_bundle(export_with("stop", "sensor_health.on_fault=stop"));
  ASSERT_TRUE(rt);
  run = run_with_frozen_sensor(*rt, 36, 30);
  EXPECT_TRUE(run.flags[35] & kSafeStop);
  const FaultRun after = run_with_frozen_sensor(*rt, 5, 100);
  for (uint32_t f : after.flags) EXPECT_TRUE(f & kSafeStop) << "latched until reset()";
  EXPECT_FLOAT_EQ(after.action0.back(), 33.0f);
  ASSERT_TRUE(rt->reset().ok());
  const FaultRun reset = run_with_frozen_sensor(*rt, 5, 100);
  EXPECT_FALSE(reset.flags.back() & kSafeStop);
  EXPECT_FLOAT_EQ(reset.action0.back(), 4.0f);
  // A bad setting is refused at export, naming the key.
  const auto bad =
      test::run_craft("export --estimator " + root_->file("run") +
                      " --set sensor_health.frozen_after_s=-1 --out " + scratch_.file("bad"));
  EXPECT_EQ(bad.exit_code, 1) << bad.err;
  EXPECT_NE(bad.err.find("sensor_health.frozen_after_s"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(scratch_.file("bad")));
}

/// The files of a packed bundle of the fuzz corpus (fuzz/fuzz_util.h: a flag byte, then per
/// file a 1-byte name length, the name, a 4-byte little-endian size and the bytes) into `dir`.
void unpack_corpus_bundle(const std::string& packed, const std::string& dir) {
  const std::string bytes = read_file(packed);
  for (size_t i = 1; i < bytes.size();) {
    const size_t name_length = static_cast<uint8_t>(bytes[i++]);
    const std::string name = bytes.substr(i, name_length);
    i += name_length;
    size_t size = 0;
    for (int b = 0; b < 4; ++b)
      size |= static_cast<size_t>(static_cast<uint8_t>(bytes[i++])) << (8 * b);
    fs::create_directories(fs::path(dir + "/" + name).parent_path());
    write_file_atomic(dir + "/" + name, bytes.substr(i, size));
    i += size;
  }
}

// A bundle exported before the robot was data (manifest version 1, as the fuzz corpus keeps
// one): its 16 named joints drive every command, its recovery is the trajectory it holds (named
// joints, with "arm"), and it has no safety limits.
TEST_F(RuntimeBundle, AVersionOneBundleStillLoadsAndSteps) {
  const std::string b = scratch_.file("v1");
  unpack_corpus_bundle(
      std::string(CRAFT_SOURCE_DIR) + "/fuzz/corpus/fuzz_bundle/bundle_as_exported", b);
  ASSERT_EQ(load_json_file(b + "/manifest.json")["format_version"], 1);
  std::unique_ptr<Runtime> rt = load_bundle(b);
  ASSERT_TRUE(rt);
  const RuntimeInfo& info = rt->info();
  EXPECT_EQ(info.joint_names.size(), 16u);
  EXPECT_EQ(info.joint_names.front(), "left_j1");
  EXPECT_EQ(info.action_names, info.joint_names);
  EXPECT_EQ(info.recovery, "trajectory");
  EXPECT_EQ(info.safety, "off");
  EXPECT_TRUE(info.robot_cameras.empty());
  EXPECT_FALSE(run_with_frozen_sensor(*rt, 40, 30).flags.empty());
  // A version-1 manifest whose io is not what version 1 wrote names the field.
  Json m = load_json_file(b + "/manifest.json");
  m["io"]["joint_names"] = 16;
  test::rewrite_manifest(b, m);
  std::unique_ptr<Runtime> bad;
  const Status s = Runtime::load(b, {}, &bad);
  EXPECT_EQ(s.code, StatusCode::kCorrupt);
  EXPECT_NE(s.message.find("io.joint_names (a version-1 manifest): expected the joints' names, "
                           "found 16"),
            std::string::npos)
      << s.message;
}

// A bundle exported before sensor health existed has no "sensor_health": the defaults apply.
TEST_F(RuntimeBundle, BundleWithoutSensorHealthGetsTheDefaults) {
  const std::string b = copy_bundle();
  Json m = load_json_file(b + "/manifest.json");
  ASSERT_TRUE(m.contains("sensor_health"));
  m.erase("sensor_health");
  test::rewrite_manifest(b, m);
  std::unique_ptr<Runtime> rt = load_bundle(b);
  ASSERT_TRUE(rt);
  EXPECT_EQ(rt->info().on_sensor_fault, "hold");
  EXPECT_TRUE(run_with_frozen_sensor(*rt, 40, 30).flags[39] & kSensorFrozen);
}

}  // namespace
}  // namespace craft::runtime
