#include "rollout/perception_scores.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/stats.h"
#include "rollout/rollout_trace.h"

namespace craft::rollout {

namespace {

constexpr int kFailure = static_cast<int>(Affordance::kFailure);

int argmax(const std::array<float, kNumAffordances>& p) {
  return static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin());
}

int64_t total(const Confusion& c) {
  int64_t n = 0;
  for (const auto& row : c) {
    for (int64_t v : row) n += v;
  }
  return n;
}

double accuracy(const Confusion& c) {
  int64_t hits = 0;
  for (int k = 0; k < kNumAffordances; ++k) hits += c[k][k];
  const int64_t n = total(c);
  return n > 0 ? static_cast<double>(hits) / static_cast<double>(n)
               : std::numeric_limits<double>::quiet_NaN();
}

Json fraction_or_null(int64_t part, int64_t whole) {
  return whole > 0 ? Json(static_cast<double>(part) / static_cast<double>(whole)) : Json(nullptr);
}

/// The confusion as rows of counts, and recall (of each truth) and precision (of each estimate).
Json confusion_json(const Confusion& c) {
  Json rows = Json::array(), per_class = Json::object();
  for (int k = 0; k < kNumAffordances; ++k) {
    rows.push_back(c[k]);
    int64_t truth = 0, estimated = 0;
    for (int j = 0; j < kNumAffordances; ++j) {
      truth += c[k][j];
      estimated += c[j][k];
    }
    per_class[affordance_name(k)] = {{"recall", fraction_or_null(c[k][k], truth)},
                                     {"precision", fraction_or_null(c[k][k], estimated)}};
  }
  const double a = accuracy(c);
  return {{"counts", rows},
          {"rows", "truth"},
          {"columns", "estimate"},
          {"accuracy", std::isnan(a) ? Json(nullptr) : Json(a)},
          {"classes", per_class}};
}

}  // namespace

void PerceptionScores::add(const PerceptionScores& other) {
  for (int k = 0; k < kNumAffordances; ++k) {
    for (int j = 0; j < kNumAffordances; ++j) {
      confirmed[k][j] += other.confirmed[k][j];
      raw[k][j] += other.raw[k][j];
    }
    auto& delays = onset_delays_s[static_cast<size_t>(k)];
    const auto& more = other.onset_delays_s[static_cast<size_t>(k)];
    delays.insert(delays.end(), more.begin(), more.end());
    onsets[static_cast<size_t>(k)] += other.onsets[static_cast<size_t>(k)];
    unconfirmed[static_cast<size_t>(k)] += other.unconfirmed[static_cast<size_t>(k)];
  }
  scored_s += other.scored_s;
  false_failure_s += other.false_failure_s;
  missed_failure_s += other.missed_failure_s;
}

double PerceptionScores::confirmed_accuracy() const {
  return accuracy(confirmed);
}
double PerceptionScores::raw_accuracy() const {
  return accuracy(raw);
}

PerceptionScores score_perception(const std::vector<StepTrace>& steps, double dt_s) {
  PerceptionScores s;
  for (size_t i = 0; i < steps.size(); ++i) {
    const StepTrace& step = steps[i];
    const int truth = step.label, z = step.z;
    ++s.confirmed[truth][z];
    ++s.raw[truth][argmax(step.probabilities)];
    if (z == kFailure && truth != kFailure) s.false_failure_s += dt_s;
    if (truth == kFailure && z != kFailure) s.missed_failure_s += dt_s;
    // A truth onset: the span of this label from step i on, and the first step z reaches it.
    if (i == 0 || steps[i - 1].label == step.label) continue;
    const auto k = static_cast<size_t>(truth);
    ++s.onsets[k];
    size_t j = i;
    while (j < steps.size() && steps[j].label == step.label && steps[j].z != step.label) ++j;
    if (j < steps.size() && steps[j].label == step.label) {
      s.onset_delays_s[k].push_back(steps[j].t_s - step.t_s);
    } else {
      ++s.unconfirmed[k];
    }
  }
  s.scored_s = static_cast<double>(steps.size()) * dt_s;
  return s;
}

Json to_json(const PerceptionScores& s) {
  Json delays = Json::object();
  for (int k = 0; k < kNumAffordances; ++k) {
    const auto& d = s.onset_delays_s[static_cast<size_t>(k)];
    delays[affordance_name(k)] = {
        {"onsets", s.onsets[static_cast<size_t>(k)]},
        {"unconfirmed", s.unconfirmed[static_cast<size_t>(k)]},
        {"p50_s", d.empty() ? Json(nullptr) : Json(percentile(d, 50.0))},
        {"max_s", d.empty() ? Json(nullptr) : Json(*std::max_element(d.begin(), d.end()))}};
  }
  const auto share = [&](double seconds) {
    return s.scored_s > 0 ? Json(seconds / s.scored_s) : Json(nullptr);
  };
  return {{"confirmed", confusion_json(s.confirmed)},
          {"raw", confusion_json(s.raw)},
          {"scored_s", s.scored_s},
          {"false_failure_s", s.false_failure_s},
          {"false_failure_share", share(s.false_failure_s)},
          {"missed_failure_s", s.missed_failure_s},
          {"missed_failure_share", share(s.missed_failure_s)},
          {"onset_to_confirmation", delays}};
}

}  // namespace craft::rollout
