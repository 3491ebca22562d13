#include "estimator/online_filter.h"

#include <algorithm>
#include <cmath>

#include "core/stats.h"

namespace craft::estimator {

namespace {

constexpr int kFailure = static_cast<int>(Affordance::kFailure);

}  // namespace

void OnlineFilterConfig::validate(const std::string& source, const std::string& where) const {
  if (!(ema_alpha > 0.0 && ema_alpha <= 1.0)) {
    config_value_error(source, where + ".ema_alpha", "a value in (0, 1]",
                       std::to_string(ema_alpha));
  }
  if (!(duration_ms >= 0.0) || !std::isfinite(duration_ms)) {
    config_value_error(source, where + ".duration_ms", ">= 0", std::to_string(duration_ms));
  }
}

OnlineFilterConfig online_filter_config_from_json(JsonFields fields) {
  // Not parse_fields: the messages name the object's own path, which differs per caller.
  OnlineFilterConfig c;
  read_fields(fields, c);
  fields.finish();
  c.validate(fields.source(), fields.where());
  return c;
}

AffordanceFilter::AffordanceFilter(OnlineFilterConfig config) : config_(config) {
  config_.validate();
  reset();
}

void AffordanceFilter::reset() {
  smoothed_.fill(0.0);
  started_ = false;
  state_ = static_cast<int>(Affordance::kNoContact);
  candidate_ = state_;
  candidate_since_s_ = 0.0;
}

int AffordanceFilter::update(const std::array<float, kNumAffordances>& probabilities,
                             double time_s) {
  for (int k = 0; k < kNumAffordances; ++k) {
    const double p = probabilities[static_cast<size_t>(k)];
    smoothed_[static_cast<size_t>(k)] =
        started_
            ? config_.ema_alpha * p + (1.0 - config_.ema_alpha) * smoothed_[static_cast<size_t>(k)]
            : p;
  }
  const int leader =
      static_cast<int>(std::max_element(smoothed_.begin(), smoothed_.end()) - smoothed_.begin());
  if (!started_ || leader != candidate_) {
    candidate_ = leader;
    candidate_since_s_ = time_s;
  }
  started_ = true;
  // A small tolerance so that a duration equal to a whole number of steps confirms on time
  // despite rounding in the timestamps.
  if (candidate_ != state_ &&
      (time_s - candidate_since_s_) * 1000.0 >= config_.duration_ms - 1e-6) {
    state_ = candidate_;
  }
  return state_;
}

std::vector<int> filter_sequence(
    const OnlineFilterConfig& config,
    const std::vector<std::array<float, kNumAffordances>>& probabilities,
    const std::vector<double>& times_s) {
  CRAFT_DEMAND(probabilities.size() == times_s.size(), "one time per probability vector");
  AffordanceFilter filter(config);
  std::vector<int> states;
  states.reserve(probabilities.size());
  for (size_t t = 0; t < probabilities.size(); ++t) {
    states.push_back(filter.update(probabilities[t], times_s[t]));
  }
  return states;
}

OnlineMetrics online_metrics(const std::vector<OnlineEpisode>& episodes,
                             const OnlineFilterConfig& config) {
  std::vector<double> latencies_ms;
  int64_t onsets = 0;
  int64_t episodes_with_failure = 0;
  int64_t episodes_detected = 0;
  int64_t false_alarms = 0;
  int64_t false_alarms_success = 0;
  int64_t success_episodes = 0;
  double non_failure_s = 0.0;
  for (const auto& e : episodes) {
    CRAFT_DEMAND(e.times_s.size() == e.truth.size() && e.truth.size() == e.states.size(),
                 "one truth and state per step");
    const size_t n = e.truth.size();
    const bool success_episode = e.torque_condition == "sufficient";
    if (success_episode) ++success_episodes;
    bool has_failure = false;
    bool detected_any = false;
    for (size_t t = 0; t < n; ++t) {
      // A step owns the time until the next step (the last one a median step).
      const double dt = t + 1 < n ? e.times_s[t + 1] - e.times_s[t]
                                  : (n > 1 ? (e.times_s[n - 1] - e.times_s[0]) / (n - 1) : 0.0);
      if (e.truth[t] != kFailure) non_failure_s += dt;
      const bool entered_failure =
          e.states[t] == kFailure && (t == 0 || e.states[t - 1] != kFailure);
      if (entered_failure && e.truth[t] != kFailure) {
        ++false_alarms;
        if (success_episode) ++false_alarms_success;
      }
      if (e.truth[t] == kFailure && (t == 0 || e.truth[t - 1] != kFailure)) {
        has_failure = true;
        ++onsets;
        for (size_t u = t; u < n && e.truth[u] == kFailure; ++u) {
          if (e.states[u] == kFailure) {
            latencies_ms.push_back(1000.0 * (e.times_s[u] - e.times_s[t]));
            detected_any = true;
            break;
          }
        }
      }
    }
    if (has_failure) {
      ++episodes_with_failure;
      if (detected_any) ++episodes_detected;
    }
  }
  OnlineMetrics m;
  m.filter = config;
  m.num_episodes = static_cast<int64_t>(episodes.size());
  if (!latencies_ms.empty()) {
    double sum = 0.0;
    for (const double v : latencies_ms) sum += v;
    m.latency_median_ms = percentile(latencies_ms, 50.0);
    m.latency_p95_ms = percentile(latencies_ms, 95.0);
    m.latency_mean_ms = sum / static_cast<double>(latencies_ms.size());
    m.latency_max_ms = *std::max_element(latencies_ms.begin(), latencies_ms.end());
  }
  m.num_failure_onsets = onsets;
  m.onsets_detected = static_cast<int64_t>(latencies_ms.size());
  m.episodes_with_failure = episodes_with_failure;
  if (episodes_with_failure > 0) {
    m.failure_detection_rate = static_cast<double>(episodes_detected) / episodes_with_failure;
  }
  m.false_failure_alarms = false_alarms;
  m.non_failure_minutes = non_failure_s / 60.0;
  if (m.non_failure_minutes > 0) {
    m.false_failure_alarms_per_min = static_cast<double>(false_alarms) / m.non_failure_minutes;
  }
  m.success_episodes = success_episodes;
  m.false_failure_alarms_success_episodes = false_alarms_success;
  return m;
}

Json to_json(const OnlineMetrics& m) {
  const auto value = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
  return {{"filter", to_json(m.filter)},
          {"num_episodes", m.num_episodes},
          {"failure_latency_ms",
           {{"median", value(m.latency_median_ms)},
            {"p95", value(m.latency_p95_ms)},
            {"mean", value(m.latency_mean_ms)},
            {"max", value(m.latency_max_ms)}}},
          {"num_failure_onsets", m.num_failure_onsets},
          {"onsets_detected", m.onsets_detected},
          {"episodes_with_failure", m.episodes_with_failure},
          {"failure_detection_rate", value(m.failure_detection_rate)},
          {"false_failure_alarms", m.false_failure_alarms},
          {"non_failure_minutes", m.non_failure_minutes},
          {"false_failure_alarms_per_min", value(m.false_failure_alarms_per_min)},
          {"success_episodes", m.success_episodes},
          {"false_failure_alarms_success_episodes", m.false_failure_alarms_success_episodes}};
}

}  // namespace craft::estimator
