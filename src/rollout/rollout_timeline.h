#pragma once
// A closed-loop rollout's Fig. 4-style timeline picture (of rollout/rollout_trace.h's record):
// camera frames, SA maps, the RA1/RA2 strips, and the estimator's z over time with the mode.

#include <string>

#include "rollout/rollout_trace.h"
#include "signals/tactile.h"

namespace craft::rollout {

inline constexpr const char* kTimelineCamera = "global";

/// Writes the timeline PNG atomically.
void render_rollout_timeline(const RolloutTrace& trace,
                             const signals::TactileTransformConfig& transform,
                             const std::string& path);

}  // namespace craft::rollout
