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
#include "estimator/estimator_input.h"
#include "signals/tactile.h"

namespace craft::datasets {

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
  double control_rate_hz = kDefaultControlRateHz;
  double tactile_rate_hz = 0.0;
  TactileGeometry geometry;
  RobotDescription robot;
  std::vector<CommandRange> command_ranges;  ///< what its commands did (run.json records it)
  std::vector<uint8_t> labels;
  std::vector<double> times_s;     ///< per control step
  std::vector<int64_t> step_ends;  ///< tactile_step_ends
};

/// Reads the episodes of `data_dir` (list_episode_files; only those named in `only` when it is
/// not empty) and checks each has tactile data and labels, and that they share one skin and
/// one robot (Error naming the files otherwise).
std::vector<EstimatorEpisodeInfo> scan_estimator_episodes(
    const std::string& data_dir, const std::vector<std::string>& only = {});

/// The first control step whose scalogram stack and band-passed history are complete (both
/// estimators use the same steps, so they are scored on the same samples).
int64_t first_complete_step(const EstimatorEpisodeInfo& info,
                            const signals::TactileTransformConfig& config);

/// Samples of `episodes` (names into `infos`): for training, windows drawn per class; for
/// validation (`per_class` false), every val_stride_s from the first complete step.
estimator::EstimatorSamples build_estimator_samples(const std::vector<EstimatorEpisodeInfo>& infos,
                                                    const std::vector<std::string>& episodes,
                                                    const signals::TactileTransformConfig& config,
                                                    estimator::EstimatorInput input, bool per_class,
                                                    const EstimatorSampling& sampling,
                                                    const std::string& what);

/// Every control step's sample of one episode (online evaluation), [T, sample...]. Steps
/// before the first complete one are included (the stream's zero-filled start).
estimator::EstimatorSamples episode_step_samples(const EstimatorEpisodeInfo& info,
                                                 const signals::TactileTransformConfig& config,
                                                 estimator::EstimatorInput input);

}  // namespace craft::datasets
