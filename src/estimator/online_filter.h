#pragma once
// The estimator's online post-processing (paper Sec. 2.4): an exponential moving average over
// the predicted class probabilities, then a duration filter that confirms a new state only
// once the same class has led for at least duration_ms. Timestamps drive the filter, so it
// behaves the same at any control or tactile rate.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"

namespace craft::estimator {

using craft::to_json;  // the config structs' generic mapping beside this module's own

struct OnlineFilterConfig {
  /// Weight of the newest probabilities: s <- alpha * p + (1 - alpha) * s. 1 = no smoothing.
  double ema_alpha = 0.3;
  /// A class must lead the smoothed probabilities this long before the state switches.
  double duration_ms = 120.0;
  template <class V>
  void fields(V& v) {
    v("ema_alpha", ema_alpha);
    v("duration_ms", duration_ms);
  }
  /// `where`: the object's path in `source`, for the messages ("online", "filter", ...).
  void validate(const std::string& source = "", const std::string& where = "online") const;
};
OnlineFilterConfig online_filter_config_from_json(JsonFields fields);

/// Feed one probability vector per estimator step, in time order.
class AffordanceFilter {
 public:
  explicit AffordanceFilter(OnlineFilterConfig config = {});
  /// Forgets the history; the state returns to no-contact.
  void reset();
  /// probabilities: one per class (kNumAffordances); time_s: the step's time. Returns the
  /// confirmed state after this step.
  int update(const std::array<float, kNumAffordances>& probabilities, double time_s);
  int state() const { return state_; }
  /// The class leading the smoothed probabilities (the state once it has held long enough).
  int candidate() const { return candidate_; }
  const std::array<double, kNumAffordances>& smoothed() const { return smoothed_; }
  const OnlineFilterConfig& config() const { return config_; }

 private:
  OnlineFilterConfig config_;
  std::array<double, kNumAffordances> smoothed_{};
  bool started_ = false;
  int state_ = static_cast<int>(Affordance::kNoContact);
  int candidate_ = static_cast<int>(Affordance::kNoContact);
  double candidate_since_s_ = 0.0;
};

/// Runs a fresh filter over one episode's per-step probabilities [T][3] at times [T];
/// returns the confirmed state per step.
std::vector<int> filter_sequence(
    const OnlineFilterConfig& config,
    const std::vector<std::array<float, kNumAffordances>>& probabilities,
    const std::vector<double>& times_s);

/// One held-out episode as the online evaluation sees it.
struct OnlineEpisode {
  std::string name;
  std::string torque_condition;
  std::vector<double> times_s;  ///< [T] step times
  std::vector<uint8_t> truth;   ///< [T] labelled affordance
  std::vector<int> states;      ///< [T] filtered estimator state
};

/// Sequence metrics over held-out episodes:
/// - failure onsets are steps where the truth enters failure; an onset is detected when the
///   filtered state is failure at some step of that failure segment, with latency = first
///   such time - onset time (0 when the state was already failure);
/// - a false failure alarm is a switch of the filtered state into failure at a step whose
///   truth is not failure; the rate is per minute of non-failure truth time;
/// - per-episode failure detection rate: episodes with a failure segment where at least one
///   onset was detected, over episodes with a failure segment.
struct OnlineMetrics {
  OnlineFilterConfig filter;
  int64_t num_episodes = 0;
  /// Over the detected onsets; none when no onset was detected.
  std::optional<double> latency_median_ms, latency_p95_ms, latency_mean_ms, latency_max_ms;
  int64_t num_failure_onsets = 0;
  int64_t onsets_detected = 0;
  int64_t episodes_with_failure = 0;
  std::optional<double> failure_detection_rate;  ///< none without a failure episode
  int64_t false_failure_alarms = 0;
  double non_failure_minutes = 0.0;
  std::optional<double> false_failure_alarms_per_min;  ///< none without non-failure time
  int64_t success_episodes = 0;
  int64_t false_failure_alarms_success_episodes = 0;
};
/// eval.json's "online": the latencies under "failure_latency_ms" {"median", "p95", "mean",
/// "max"}, and a value that was not measured as null.
Json to_json(const OnlineMetrics& metrics);

OnlineMetrics online_metrics(const std::vector<OnlineEpisode>& episodes,
                             const OnlineFilterConfig& config);

}  // namespace craft::estimator
