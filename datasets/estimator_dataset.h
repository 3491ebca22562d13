#pragma once
// The estimator's samples: per control step, the RA1/RA2 scalogram stack or the band-passed
// series of both sensors (signals/tactile.h), with the step's affordance label.
//
// Training windows are drawn per class from the training episodes (windows_per_class each,
// seeded); validation takes every val_stride_s of the held-out episodes. Each sample's
// transform is computed once per dataset build (optionally cached on disk), never per epoch.
// Episodes are read one at a time under a lock (no HDF5 handle is shared between threads)
// and transformed in parallel.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "datasets/episode.h"
#include "signals/tactile.h"

namespace craft {

enum class EstimatorInput { kScalograms, kBandpassed };

/// A set of samples, row-major: sample i is data[i * sample_size() ...].
struct EstimatorSamples {
  /// [C, F, W] scalogram stack (C = 2 sensors x 2 bands x frames) or [C, L] band-passed
  /// series (C = 2 sensors x 2 bands).
  std::vector<int64_t> sample_shape;
  std::vector<float> data;
  std::vector<uint8_t> labels;
  std::vector<int32_t> episode;  ///< index into episode_names
  std::vector<int32_t> step;     ///< control step in its episode
  std::vector<std::string> episode_names;

  int64_t size() const { return static_cast<int64_t>(labels.size()); }
  int64_t sample_size() const;
  const float* sample(int64_t i) const { return data.data() + i * sample_size(); }
  std::vector<int64_t> label_counts() const;
};

struct EstimatorSampling {
  int64_t windows_per_class = 1000;
  double val_stride_s = 0.1;
  uint64_t seed = 0;
  std::string cache_dir;  ///< "" = no disk cache
  int workers = 1;
  bool progress = true;
};

/// Metadata of one episode, read without its images or tactile data kept.
struct EstimatorEpisodeInfo {
  std::string name;  ///< file name inside the data folder
  std::string path;
  std::string torque_condition;
  double tactile_rate_hz = 0.0;
  std::vector<uint8_t> labels;
  std::vector<double> times_s;     ///< per control step
  std::vector<int64_t> step_ends;  ///< tactile_step_ends
};

/// Reads the episodes of `data_dir` (list_episode_files; only those named in `only` when it is
/// not empty) and checks each has tactile data and labels (Error naming the file otherwise).
std::vector<EstimatorEpisodeInfo> scan_estimator_episodes(
    const std::string& data_dir, const std::vector<std::string>& only = {});

/// Tactile samples a sensor at `tactile_rate_hz` must have delivered before both estimators'
/// inputs (scalogram stack and band-passed history) are complete. Before that the streaming
/// input is partly zero-filled, unlike anything the networks were trained on, so the online
/// path gives no estimate (OnlineEstimator, online evaluation).
int64_t complete_history_samples(const signals::TactileTransformConfig& config,
                                 double tactile_rate_hz);

/// The first control step whose scalogram stack and band-passed history are complete (both
/// estimators use the same steps, so they are scored on the same samples).
int64_t first_complete_step(const EstimatorEpisodeInfo& info,
                            const signals::TactileTransformConfig& config);

/// The per-sample shape the transform produces at `tactile_rate_hz`.
std::vector<int64_t> estimator_sample_shape(const signals::TactileTransformConfig& config,
                                            double tactile_rate_hz, EstimatorInput input);

/// Samples of `episodes` (names into `infos`): for training, windows drawn per class; for
/// validation (`per_class` false), every val_stride_s from the first complete step.
EstimatorSamples build_estimator_samples(const std::vector<EstimatorEpisodeInfo>& infos,
                                         const std::vector<std::string>& episodes,
                                         const signals::TactileTransformConfig& config,
                                         EstimatorInput input, bool per_class,
                                         const EstimatorSampling& sampling,
                                         const std::string& what);

/// Every control step's sample of one episode (online evaluation), [T, sample...]. Steps
/// before the first complete one are included (the stream's zero-filled start).
EstimatorSamples episode_step_samples(const EstimatorEpisodeInfo& info,
                                      const signals::TactileTransformConfig& config,
                                      EstimatorInput input);

}  // namespace craft
