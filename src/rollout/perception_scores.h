#pragma once
// How the affordance estimator's z agreed with the plant's truth in closed loop: what offline
// Table 1 cannot show, since a policy's own states (a lost seat, a skating bit) are rare in
// demonstrations. Scored per rollout from its StepTrace, pooled over a set of rollouts, and
// written to summary.json's "perception" (docs/closed-loop.md).

#include <array>
#include <cstdint>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"

namespace craft::rollout {

struct StepTrace;  // rollout/rollout_trace.h, whose RolloutRecord holds these scores

/// Steps counted [truth label][estimated affordance].
using Confusion = std::array<std::array<int64_t, kNumAffordances>, kNumAffordances>;

struct PerceptionScores {
  Confusion confirmed{};  ///< against the confirmed z (after the EMA and the duration filter)
  Confusion raw{};        ///< against the argmax of the estimator's probabilities
  double scored_s = 0.0;  ///< time scored: steps x the control period
  double false_failure_s = 0.0;   ///< z confirmed failure while the truth was not failure
  double missed_failure_s = 0.0;  ///< the truth was failure while z was not
  /// Per class: the seconds from each truth onset (a step whose label differs from the step
  /// before) to the first step of that truth span where z equals it.
  std::array<std::vector<double>, kNumAffordances> onset_delays_s;
  std::array<int64_t, kNumAffordances> onsets{};       ///< truth onsets per class
  std::array<int64_t, kNumAffordances> unconfirmed{};  ///< onsets z never reached in their span

  /// Pools another set of scores into this one.
  void add(const PerceptionScores& other);
  /// Share of scored steps where the confirmed (raw) estimate equals the truth; NaN if none.
  double confirmed_accuracy() const;
  double raw_accuracy() const;
};

/// Scores one rollout's steps, each `dt_s` long.
PerceptionScores score_perception(const std::vector<StepTrace>& steps, double dt_s);

/// summary.json's "perception": the counts, the accuracies, recall and precision per class for
/// both estimates, the false and missed failure times (and their share of the scored time), and
/// the onset delays (p50, max, and how many were never confirmed) per class.
Json to_json(const PerceptionScores& scores);

}  // namespace craft::rollout
