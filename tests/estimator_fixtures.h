#pragma once
// Synthetic estimator datasets for tests: real HDF5 episode files (datasets/episode.h) whose
// tactile spectra differ by class, so a working pipeline must learn them.
//   no-contact: sensor noise only; success: a 30 Hz vibration (RA1 band);
//   failure: 110 Hz + 170 Hz chatter (RA2 band).
// A skin of 3-axis taxels carries the success vibration on the normal axis (z) and the failure
// chatter as shear (x, y), which the field magnitude all but hides.
// "sufficient" episodes go no-contact -> success; "insufficient" ones no-contact -> success ->
// failure, so failure has an onset inside the episode.

#include <cmath>
#include <random>
#include <string>

#include "core/fs.h"
#include "datasets/episode.h"

namespace craft::test {

struct SyntheticEpisodeSpec {
  int64_t steps = 200;  ///< control steps at 50 Hz
  double tactile_rate_hz = 1000.0;
  bool failure = false;        ///< insufficient torque
  int64_t contact_step = 50;   ///< first success step
  int64_t failure_step = 110;  ///< first failure step (failure episodes)
  bool timestamps = false;     ///< write t and tactile_t
  uint64_t seed = 0;
  int64_t joints = 14;  ///< qpos/action width (ACT's; the simulator's bundles take 16)
  int64_t sensors = 2;  ///< the skin: S x M taxels of 1 or 3 axes
  int64_t taxels = 5;
  int64_t axes = 1;
};

inline Episode synthetic_episode(const SyntheticEpisodeSpec& spec) {
  Episode e;
  e.sim = true;
  e.control_rate_hz = 50.0;
  e.tactile_rate_hz = spec.tactile_rate_hz;
  e.torque_condition = spec.failure ? "insufficient" : "sufficient";
  e.task = "unscrew";
  const int64_t T = spec.steps;
  e.qpos = NdArray<float>({T, spec.joints});
  e.qvel = NdArray<float>({T, spec.joints});
  e.action = NdArray<float>({T, spec.joints});
  for (int64_t t = 0; t < T; ++t) {
    uint8_t label = 0;
    if (t >= spec.contact_step) label = 1;
    if (spec.failure && t >= spec.failure_step) label = 2;
    e.labels.push_back(label);
  }
  const int64_t per_step = static_cast<int64_t>(std::llround(spec.tactile_rate_hz / 50.0));
  const int64_t N = T * per_step;
  const int64_t S = spec.sensors, M = spec.taxels, A = spec.axes;
  e.tactile =
      NdArray<float>(A == 1 ? std::vector<int64_t>{N, S, M} : std::vector<int64_t>{N, S, M, 3});
  if (M != 1 && M != 5) {
    e.tactile_layout_mm = NdArray<float>({M, 2});
    for (int64_t m = 0; m < M; ++m) {
      e.tactile_layout_mm.data[static_cast<size_t>(2 * m)] =
          -7.0f + 4.7f * static_cast<float>(m % 4);
      e.tactile_layout_mm.data[static_cast<size_t>(2 * m + 1)] =
          -7.0f + 4.7f * static_cast<float>(m / 4 % 4);
    }
  }
  std::mt19937_64 rng(spec.seed * 7919 + (spec.failure ? 1 : 0));
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_real_distribution<double> phase(0.0, 6.283185307179586);
  const double p1 = phase(rng), p2 = phase(rng), p3 = phase(rng);
  for (int64_t n = 0; n < N; ++n) {
    const double time = static_cast<double>(n) / spec.tactile_rate_hz;
    const int64_t step = std::min<int64_t>(T - 1, n / per_step);
    const uint8_t label = e.labels[static_cast<size_t>(step)];
    const double hum = label == 1 ? 2.0 * std::sin(2 * M_PI * 30.0 * time + p1) : 0.0;
    const double chatter = label == 2 ? 1.5 * std::sin(2 * M_PI * 110.0 * time + p2) +
                                            1.5 * std::sin(2 * M_PI * 170.0 * time + p3)
                                      : 0.0;
    for (int64_t s = 0; s < S; ++s) {
      for (int64_t m = 0; m < M; ++m) {
        const double gain = 0.8 + 0.1 * static_cast<double>(m % 5) + 0.05 * static_cast<double>(s);
        const double normal = 50.0 + 5.0 * (label != 0);
        float* v = e.tactile.data.data() + ((n * S + s) * M + m) * A;
        if (A == 1) {
          v[0] = static_cast<float>(normal + gain * (hum + chatter) + noise(rng));
        } else {
          v[0] = static_cast<float>(2.0 + gain * chatter + noise(rng));
          v[1] = static_cast<float>(-1.0 - gain * chatter + noise(rng));
          v[2] = static_cast<float>(normal + gain * hum + noise(rng));
        }
      }
    }
  }
  if (spec.timestamps) {
    for (int64_t t = 0; t < T; ++t) e.t.push_back(static_cast<double>(t) / 50.0);
    for (int64_t n = 0; n < N; ++n) {
      e.tactile_t.push_back(static_cast<double>(n) / spec.tactile_rate_hz -
                            0.5 / spec.tactile_rate_hz);
    }
  }
  return e;
}

/// Writes `per_condition` sufficient and `per_condition` insufficient episodes into `dir`.
inline void write_synthetic_dataset(const std::string& dir, int per_condition,
                                    SyntheticEpisodeSpec spec = {}) {
  make_dirs(dir);
  for (int i = 0; i < 2 * per_condition; ++i) {
    spec.failure = i % 2 == 1;
    spec.seed = static_cast<uint64_t>(i);
    char name[64];
    std::snprintf(name, sizeof name, "/episode_%03d.hdf5", i);
    datasets::write_episode(dir + name, synthetic_episode(spec));
  }
}

/// A small, fast estimator config for the synthetic data.
inline std::string tiny_estimator_config(const std::string& model_type) {
  const std::string model =
      model_type == "cwt_cnn"
          ? R"("model": {"type": "cwt_cnn", "channels": [8, 16], "dropout": 0.0})"
          : R"("model": {"type": "seq_mlp", "hidden": [32], "dropout": 0.0})";
  return R"({
  "kind": "estimator",
  )" + model +
         R"(,
  "signals": {"num_scales": 16, "image_height": 16, "image_width": 16, "frame_length_s": 0.128,
              "frame_hop_s": 0.064, "num_frames": 4, "cwt_window_s": 0.512},
  "data": {"val_fraction": 0.25, "seed": 3, "windows_per_class": 48, "val_stride_s": 0.1,
           "workers": 1},
  "train": {"epochs": 6, "batch_size": 16, "lr": 0.003, "log_every": 3, "seed": 5},
  "compute": {"threads": 1},
  "online": {"ema_alpha": 0.5, "duration_ms": 40}
})";
}

/// The paper-sized CWT+CNN estimator config (the values of configs/estimator_cwt_cnn.json, kept
/// here so that tuning the shipped file does not change what the tests train), written to
/// `path`; returns the path.
inline std::string write_paper_estimator_config(const std::string& path) {
  write_file_atomic(path, R"({
  "kind": "estimator",
  "model": {"type": "cwt_cnn", "channels": [32, 64, 128, 128], "stem_stride": 2, "dropout": 0.2},
  "signals": {
    "ra1_low_hz": 5.0, "ra1_high_hz": 150.0, "ra2_low_hz": 20.0, "ra2_high_hz": 200.0,
    "num_scales": 32, "image_height": 32, "image_width": 16,
    "frame_length_s": 0.256, "frame_hop_s": 0.064, "num_frames": 4, "cwt_window_s": 1.024,
    "aggregation": "mean"
  },
  "data": {"val_fraction": 0.2, "seed": 0, "windows_per_class": 1000, "val_stride_s": 0.2},
  "train": {"epochs": 20, "batch_size": 64, "lr": 0.001, "weight_decay": 0.0001,
            "schedule": "cosine", "warmup_steps": 50, "log_every": 20, "seed": 0},
  "compute": {"threads": 0, "device": "cpu"},
  "online": {"ema_alpha": 0.3, "duration_ms": 120}
})");
  return path;
}

}  // namespace craft::test
