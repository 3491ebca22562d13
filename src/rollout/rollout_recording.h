#pragma once
// A closed-loop rollout written as an episode file while it runs (craft rollout --record),
// through the robot's recorder (include/craft/recorder.h), as a robot's own recording is.

#include <memory>
#include <string>
#include <vector>

#include "craft/recorder.h"
#include "domain/episode.h"
#include "rollout/rollout_trace.h"
#include "sim/unscrew_sim.h"

namespace craft::rollout {

class RolloutRecording {
 public:
  /// Opens `path` for the plant's robot and skin (`header` is sim_episode_header's, `skin` the
  /// plant's geometry). Error when the recorder refuses.
  RolloutRecording(const std::string& path, const Episode& header, const TactileGeometry& skin,
                   const sim::Observation& first);
  /// The step's tactile samples, its frames (when rendered) and its joints and command.
  void step(const sim::Observation& obs, const std::vector<float>& action);
  /// Closes with the rollout's per-step labels and its outcome.
  void close(const RolloutTrace& trace);

 private:
  std::unique_ptr<recorder::Recorder> recorder_;
  std::vector<std::string> cameras_;
  int64_t tactile_values_ = 0;
};

}  // namespace craft::rollout
