#pragma once
// Small synthetic policy episodes and tiny ACT/CACT configs, shared by the policy dataset tests
// (tests/datasets) and the policy training-run tests (tests/train).

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "act_fixtures.h"
#include "core/config.h"
#include "datasets/episode.h"
#include "models/act_options.h"
#include "policy/policy_config.h"

namespace craft::policy_fixtures {

/// The "train" and "compute" sections of a policy run that only needs trained weights (a
/// bundle to export): 4 steps at batch 2, one evaluation, one thread.
inline Json four_step_training() {
  return {{"train",
           {{"steps", 4},
            {"batch_size", 2},
            {"lr", 1e-3},
            {"log_every", 2},
            {"eval_every", 4},
            {"seed", 1}}},
          {"compute", {{"threads", 1}, {"device", "cpu"}}}};
}

/// T steps at 50 Hz, 3 cameras 24x32, 14-dim qpos/qvel/action, 1 kHz tactile, labels.
inline Episode synthetic_episode(int64_t steps, uint64_t seed, const std::string& torque) {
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

/// Writes ep0.hdf5, ep1.hdf5, ... into `dir`: episode i is synthetic_episode(steps[i], seed + i,
/// torques[i]). Returns their paths.
inline std::vector<std::string> write_synthetic_episodes(const std::string& dir,
                                                         const std::vector<int64_t>& steps,
                                                         uint64_t seed,
                                                         const std::vector<std::string>& torques) {
  std::vector<std::string> paths;
  for (size_t i = 0; i < steps.size(); ++i) {
    paths.push_back(dir + "/ep" + std::to_string(i) + ".hdf5");
    datasets::write_episode(paths.back(), synthetic_episode(steps[i], seed + i, torques.at(i)));
  }
  return paths;
}

/// write_synthetic_episodes with one torque condition for all.
inline std::vector<std::string> write_synthetic_episodes(const std::string& dir,
                                                         const std::vector<int64_t>& steps,
                                                         uint64_t seed, const std::string& torque) {
  return write_synthetic_episodes(dir, steps, seed, std::vector<std::string>(steps.size(), torque));
}

/// The training runs' data set: five `steps`-step episodes, insufficient torque first and then
/// alternating (three insufficient, two sufficient).
inline std::vector<std::string> write_mixed_synthetic_episodes(const std::string& dir,
                                                               int64_t steps, uint64_t seed) {
  return write_synthetic_episodes(
      dir, std::vector<int64_t>(5, steps), seed,
      {"insufficient", "sufficient", "insufficient", "sufficient", "insufficient"});
}

inline models::ActOptions tiny_model(bool tactile) {
  models::ActOptions o = test::small_transformer_options(/*dim_feedforward=*/64, /*nheads=*/2,
                                                         /*layers=*/1, /*latent_dim=*/4);
  o.cameras = {"global", "left_wrist", "right_wrist"};
  o.image_height = 32;
  o.image_width = 32;
  o.qpos_dim = 14;
  o.action_dim = 14;
  o.chunk_size = 8;
  if (tactile) {
    o.qvel_dim = 14;
    o.sa_sensors = 2;
    o.sa_height = 16;
    o.sa_width = 16;
    o.affordance_token = true;
  }
  return o;
}

inline policy::PolicyDataConfig tiny_data() {
  policy::PolicyDataConfig d;
  d.tactile = {{"sa_height", 16}, {"sa_width", 16}};
  return d;
}

// A run config for the fine-tuning tests: `steps` at `lr` (the backbone's too), evaluated once.
inline Json tiny_run_config(const models::ActOptions& model, int64_t steps, double lr,
                            uint32_t seed) {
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

}  // namespace craft::policy_fixtures
