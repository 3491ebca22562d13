// The EMA + duration filter and its sequence metrics on hand-made probability sequences.

#include <gtest/gtest.h>

#include "core/config.h"
#include "datasets/estimator_dataset.h"
#include "estimator/estimator_config.h"
#include "estimator/online_filter.h"
#include "estimator_fixtures.h"
#include "test_util.h"

namespace craft {
namespace {

using Probs = std::array<float, kNumAffordances>;
const Probs kNone = {1.0f, 0.0f, 0.0f};
const Probs kSuccess = {0.0f, 1.0f, 0.0f};
const Probs kFail = {0.0f, 0.0f, 1.0f};

TEST(AffordanceFilter, EmaAveragesProbabilities) {
  estimator::AffordanceFilter filter({/*ema_alpha=*/0.5, /*duration_ms=*/0.0});
  filter.update(kNone, 0.0);
  EXPECT_DOUBLE_EQ(filter.smoothed()[0], 1.0);
  filter.update(kSuccess, 0.02);
  EXPECT_DOUBLE_EQ(filter.smoothed()[0], 0.5);
  EXPECT_DOUBLE_EQ(filter.smoothed()[1], 0.5);
  filter.update(kSuccess, 0.04);
  EXPECT_DOUBLE_EQ(filter.smoothed()[0], 0.25);
  EXPECT_DOUBLE_EQ(filter.smoothed()[1], 0.75);
  EXPECT_EQ(filter.state(), 1);
}

TEST(AffordanceFilter, DurationFilterWaitsForTheHoldTime) {
  estimator::AffordanceFilter filter({/*ema_alpha=*/1.0, /*duration_ms=*/100.0});
  std::vector<int> states;
  for (int t = 0; t < 30; ++t) states.push_back(filter.update(t < 10 ? kNone : kFail, 0.02 * t));
  // Failure leads from t = 0.20 s; it must hold 100 ms: confirmed at 0.30 s (step 15).
  for (int t = 0; t < 15; ++t) EXPECT_EQ(states[static_cast<size_t>(t)], 0) << t;
  for (int t = 15; t < 30; ++t) EXPECT_EQ(states[static_cast<size_t>(t)], 2) << t;
}

TEST(AffordanceFilter, ShortBlipDoesNotSwitch) {
  estimator::AffordanceFilter filter({/*ema_alpha=*/1.0, /*duration_ms=*/100.0});
  for (int t = 0; t < 40; ++t) {
    const bool blip = t >= 10 && t < 14;  // 80 ms of failure, then success
    const Probs& p = blip ? kFail : (t < 10 ? kNone : kSuccess);
    const int state = filter.update(p, 0.02 * t);
    EXPECT_NE(state, 2) << "step " << t;
  }
  EXPECT_EQ(filter.state(), 1);
}

TEST(AffordanceFilter, EmaDelaysAJump) {
  // With alpha 0.3 one failure frame among no-contact cannot lead; a sustained one leads once
  // 1 - 0.7^n > 0.5, i.e. at the second frame.
  estimator::AffordanceFilter filter({/*ema_alpha=*/0.3, /*duration_ms=*/0.0});
  filter.update(kNone, 0.0);
  filter.update(kFail, 0.02);
  EXPECT_EQ(filter.state(), 0);
  filter.update(kFail, 0.04);
  EXPECT_EQ(filter.state(), 2);
}

TEST(AffordanceFilter, ResetForgets) {
  estimator::AffordanceFilter filter({0.5, 0.0});
  filter.update(kFail, 0.0);
  EXPECT_EQ(filter.state(), 2);
  filter.reset();
  EXPECT_EQ(filter.state(), 0);
  filter.update(kSuccess, 10.0);
  EXPECT_EQ(filter.state(), 1);
}

TEST(AffordanceFilter, ConfigRefusesBadValues) {
  Json bad = {{"ema_alpha", 0.0}};
  EXPECT_THROW(
      {
        try {
          estimator::online_filter_config_from_json(JsonFields(bad, "online", "cfg.json"));
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("online.ema_alpha"), std::string::npos) << e.what();
          throw;
        }
      },
      Error);
  Json unknown = {{"duration", 10}};
  EXPECT_THROW(estimator::online_filter_config_from_json(JsonFields(unknown, "online", "cfg.json")),
               Error);
}

estimator::OnlineEpisode make_episode(const std::string& torque, const std::vector<uint8_t>& truth,
                                      const std::vector<int>& states, double dt) {
  estimator::OnlineEpisode e;
  e.name = torque;
  e.torque_condition = torque;
  e.truth = truth;
  e.states = states;
  for (size_t i = 0; i < truth.size(); ++i) e.times_s.push_back(dt * static_cast<double>(i));
  return e;
}

TEST(OnlineMetrics, LatencyAlarmsAndDetection) {
  const double dt = 0.02;
  // Failure episode: onset at step 10, detected at step 14 (80 ms).
  std::vector<uint8_t> truth_f(30, 1);
  std::vector<int> states_f(30, 1);
  for (int t = 10; t < 30; ++t) truth_f[static_cast<size_t>(t)] = 2;
  for (int t = 14; t < 30; ++t) states_f[static_cast<size_t>(t)] = 2;
  // Second failure episode: onset at step 5, detected at step 15 (200 ms).
  std::vector<uint8_t> truth_g(30, 1);
  std::vector<int> states_g(30, 1);
  for (int t = 5; t < 30; ++t) truth_g[static_cast<size_t>(t)] = 2;
  for (int t = 15; t < 30; ++t) states_g[static_cast<size_t>(t)] = 2;
  // Success episode with one false alarm (steps 20-22 failure).
  std::vector<uint8_t> truth_s(3000, 1);
  std::vector<int> states_s(3000, 1);
  for (int t = 20; t < 23; ++t) states_s[static_cast<size_t>(t)] = 2;
  // Missed failure episode.
  std::vector<uint8_t> truth_m(30, 0);
  std::vector<int> states_m(30, 0);
  for (int t = 20; t < 30; ++t) truth_m[static_cast<size_t>(t)] = 2;

  const estimator::OnlineMetrics metrics =
      estimator::online_metrics({make_episode("insufficient", truth_f, states_f, dt),
                                 make_episode("insufficient", truth_g, states_g, dt),
                                 make_episode("sufficient", truth_s, states_s, dt),
                                 make_episode("insufficient", truth_m, states_m, dt)},
                                {0.3, 100.0});
  EXPECT_EQ(metrics.num_failure_onsets, 3);
  ASSERT_TRUE(metrics.latency_median_ms.has_value());
  EXPECT_NEAR(*metrics.latency_median_ms, 140.0, 1e-6);
  // eval.json's mapping of the same numbers.
  const Json m = to_json(metrics);
  EXPECT_EQ(m.at("num_failure_onsets").get<int64_t>(), 3);
  EXPECT_EQ(m.at("onsets_detected").get<int64_t>(), 2);
  EXPECT_NEAR(m.at("failure_latency_ms").at("median").get<double>(), 140.0, 1e-6);
  EXPECT_NEAR(m.at("failure_latency_ms").at("max").get<double>(), 200.0, 1e-6);
  EXPECT_NEAR(m.at("failure_latency_ms").at("p95").get<double>(), 80.0 + 0.95 * 120.0, 1e-6);
  EXPECT_NEAR(m.at("failure_detection_rate").get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(m.at("false_failure_alarms").get<int64_t>(), 1);
  EXPECT_EQ(m.at("false_failure_alarms_success_episodes").get<int64_t>(), 1);
  // Non-failure time: 10 + 5 + 3000 + 20 steps of 20 ms.
  EXPECT_NEAR(m.at("non_failure_minutes").get<double>(), 3035 * dt / 60.0, 1e-9);
  EXPECT_NEAR(m.at("false_failure_alarms_per_min").get<double>(), 60.0 / (3035 * dt), 1e-9);
}

TEST(OnlineMetrics, AlreadyFailedAtOnsetIsZeroLatency) {
  std::vector<uint8_t> truth(10, 2);
  std::vector<int> states(10, 2);
  const Json m =
      to_json(estimator::online_metrics({make_episode("insufficient", truth, states, 0.02)}, {}));
  EXPECT_DOUBLE_EQ(m.at("failure_latency_ms").at("median").get<double>(), 0.0);
  EXPECT_EQ(m.at("false_failure_alarms").get<int64_t>(), 0);
}

TEST(OnlineMetrics, WhatWasNotMeasuredIsNull) {
  // No failure anywhere: no latency and no detection rate; all of it non-failure time.
  const estimator::OnlineMetrics metrics = estimator::online_metrics(
      {make_episode("sufficient", std::vector<uint8_t>(50, 1), std::vector<int>(50, 1), 0.02)}, {});
  EXPECT_FALSE(metrics.latency_median_ms.has_value());
  EXPECT_FALSE(metrics.failure_detection_rate.has_value());
  const Json m = to_json(metrics);
  EXPECT_TRUE(m.at("failure_latency_ms").at("median").is_null());
  EXPECT_TRUE(m.at("failure_detection_rate").is_null());
  EXPECT_EQ(m.at("false_failure_alarms_per_min"), 0.0);
}

TEST(OnlineMetrics, FilterSequenceMatchesStepwiseUpdates) {
  std::vector<Probs> probs;
  std::vector<double> times;
  for (int t = 0; t < 50; ++t) {
    probs.push_back(t < 20 ? kNone : (t < 35 ? kSuccess : kFail));
    times.push_back(0.02 * t);
  }
  const estimator::OnlineFilterConfig config{0.4, 60.0};
  const auto states = estimator::filter_sequence(config, probs, times);
  estimator::AffordanceFilter filter(config);
  for (size_t t = 0; t < probs.size(); ++t) EXPECT_EQ(states[t], filter.update(probs[t], times[t]));
  EXPECT_EQ(states.back(), 2);
}

// The online path gives no estimate until the longest input window is full: at 1 kHz the
// paper config's band-passed history (4 frames x 256 samples) is the longest, and the same
// 1.024 s holds at another tactile rate.
TEST(OnlineWarmup, HistoryIsCompleteAfterTheLongestWindowAtAnyRate) {
  const test::TempDir scratch("warmup");
  const std::string path = test::write_paper_estimator_config(scratch.file("estimator.json"));
  const estimator::EstimatorConfig config =
      estimator::estimator_config_from_json(load_json_file(path), path);
  EXPECT_EQ(estimator::complete_history_samples(config.signals, 1000.0), 1024);
  EXPECT_EQ(estimator::complete_history_samples(config.signals, 500.0), 512);
  datasets::EstimatorEpisodeInfo info;
  info.tactile_rate_hz = 1000.0;
  for (int64_t k = 0; k < 100; ++k) info.step_ends.push_back(20 * k + 1);  // 50 Hz steps
  EXPECT_EQ(datasets::first_complete_step(info, config.signals), 52);  // 20 * 52 + 1 = 1041 >= 1024
}

}  // namespace
}  // namespace craft
