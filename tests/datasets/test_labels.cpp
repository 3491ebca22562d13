// Labels from outcomes (datasets/labels.h) on real HDF5 episodes whose contact step is known:
// the synthetic skin's level steps up at the first contact step (tests/estimator_fixtures.h).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/fs.h"
#include "datasets/labels.h"
#include "estimator_fixtures.h"
#include "test_util.h"

namespace craft {
namespace {

constexpr int64_t kContactStep = 50;

/// `dir` with cycle_0.hdf5 (no failure) and cycle_1.hdf5 (a failure), labelled as the
/// simulator labels them.
void write_cycles(const std::string& dir) {
  make_dirs(dir);
  test::SyntheticEpisodeSpec spec;
  spec.contact_step = kContactStep;
  spec.timestamps = true;
  for (int i = 0; i < 2; ++i) {
    spec.failure = i == 1;
    spec.seed = static_cast<uint64_t>(i);
    datasets::write_episode(dir + "/cycle_" + std::to_string(i) + ".hdf5",
                            test::synthetic_episode(spec));
  }
}

TEST(Labels, OutcomesCsvWithAHeaderAndComments) {
  test::TempDir dir("labels");
  write_file_atomic(
      dir.file("o.csv"),
      "episode,outcome\n# a comment\n\ncycle_0.hdf5, success\r\ncycle_1.hdf5,failure\n");
  const auto outcomes = datasets::read_outcomes_csv(dir.file("o.csv"));
  ASSERT_EQ(outcomes.size(), 2u);
  EXPECT_EQ(outcomes.at("cycle_0.hdf5"), datasets::Outcome::kSuccess);
  EXPECT_EQ(outcomes.at("cycle_1.hdf5"), datasets::Outcome::kFailure);

  write_file_atomic(dir.file("bad.csv"), "cycle_0.hdf5,success\ncycle_1.hdf5,stripped\n");
  test::expect_error([&] { datasets::read_outcomes_csv(dir.file("bad.csv")); },
                     {"bad.csv:2", "outcome", "stripped", "success"});
  write_file_atomic(dir.file("twice.csv"), "a.hdf5,success\na.hdf5,failure\n");
  test::expect_error([&] { datasets::read_outcomes_csv(dir.file("twice.csv")); },
                     {"twice.csv:2", "a.hdf5", "expected once"});
  write_file_atomic(dir.file("cells.csv"), "a.hdf5;success\n");
  test::expect_error([&] { datasets::read_outcomes_csv(dir.file("cells.csv")); },
                     {"cells.csv:1", "episode,outcome", "a.hdf5;success"});
  write_file_atomic(dir.file("empty.csv"), "episode,outcome\n");
  test::expect_error([&] { datasets::read_outcomes_csv(dir.file("empty.csv")); },
                     {"empty.csv", "none"});
}

TEST(Labels, NoContactUntilTheOnsetThenTheOutcome) {
  EXPECT_EQ(datasets::labels_from_onset(5, 2, datasets::Outcome::kFailure),
            (std::vector<uint8_t>{0, 0, 2, 2, 2}));
  EXPECT_EQ(datasets::labels_from_onset(3, -1, datasets::Outcome::kSuccess),
            (std::vector<uint8_t>{0, 0, 0}));
  EXPECT_EQ(datasets::labels_from_onset(3, 0, datasets::Outcome::kSuccess),
            (std::vector<uint8_t>{1, 1, 1}));
  const std::vector<int64_t> ends = {4, 8, 12};  // 4 samples per step
  EXPECT_EQ(datasets::step_of_sample(ends, 0), 0);
  EXPECT_EQ(datasets::step_of_sample(ends, 3), 0);
  EXPECT_EQ(datasets::step_of_sample(ends, 4), 1);
  EXPECT_EQ(datasets::step_of_sample(ends, 11), 2);
}

TEST(Labels, FromOutcomesAtTheSkinsContactOnset) {
  test::TempDir dir("labels");
  write_cycles(dir.file("data"));
  datasets::LabelOptions options;
  options.outcomes_file = dir.file("outcomes.csv");
  options.overwrite = true;  // the fixture's own labels
  options.progress = false;
  const std::map<std::string, datasets::Outcome> outcomes = {
      {"cycle_0.hdf5", datasets::Outcome::kSuccess}, {"cycle_1.hdf5", datasets::Outcome::kFailure}};
  const datasets::LabelReport report =
      datasets::label_from_outcomes(dir.file("data"), outcomes, options);
  ASSERT_EQ(report.episodes.size(), 2u);
  for (const datasets::LabelledEpisode& e : report.episodes) {
    EXPECT_EQ(e.onset_step, kContactStep) << e.file;
    EXPECT_NEAR(e.onset_s, kContactStep / 50.0, 1e-6) << e.file;
    const Episode episode = datasets::read_episode(dir.file("data") + "/" + e.file);
    EXPECT_EQ(episode.labels,
              datasets::labels_from_onset(e.steps, kContactStep, outcomes.at(e.file)));
    EXPECT_EQ(episode.labels_source, report.source);
  }
  EXPECT_EQ(report.source.rfind("craft label from outcomes.csv: no-contact until", 0), 0u)
      << report.source;
  EXPECT_EQ(datasets::inspect_episode(dir.file("data") + "/cycle_1.hdf5").labels_source,
            report.source);
  // Its own labels are relabelled without --overwrite.
  options.overwrite = false;
  options.onset.level = 100.0;  // past any level of the skin: no onset
  const datasets::LabelReport again =
      datasets::label_from_outcomes(dir.file("data"), outcomes, options);
  EXPECT_EQ(again.episodes.at(0).onset_step, -1);
  EXPECT_EQ(datasets::read_episode(dir.file("data") + "/cycle_0.hdf5").labels,
            std::vector<uint8_t>(static_cast<size_t>(again.episodes.at(0).steps), 0));
}

TEST(Labels, EveryProblemIsNamedBeforeAnyFileIsWritten) {
  test::TempDir dir("labels");
  write_cycles(dir.file("data"));
  const std::string before = read_file(dir.file("data") + "/cycle_0.hdf5");
  datasets::LabelOptions options;
  options.outcomes_file = "runs/outcomes.csv";
  options.progress = false;
  test::expect_error(
      [&] {
        datasets::label_from_outcomes(dir.file("data"),
                                      {{"cycle_0.hdf5", datasets::Outcome::kSuccess},
                                       {"gone.hdf5", datasets::Outcome::kFailure}},
                                      options);
      },
      {dir.file("data") + ": cannot label the episodes",
       "1 episodes have no outcome in outcomes.csv: cycle_1.hdf5",
       "1 outcomes of outcomes.csv name no episode file here: gone.hdf5",
       "2 episodes have labels that craft label did not make (--overwrite replaces them)"});
  EXPECT_EQ(read_file(dir.file("data") + "/cycle_0.hdf5"), before);
  options.onset.hold_s = -1.0;
  test::expect_error([&] { datasets::label_from_outcomes(dir.file("data"), {}, options); },
                     {"craft label", "hold_s", "> 0"});
}

}  // namespace
}  // namespace craft
