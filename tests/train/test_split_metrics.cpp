// Episode split, run folder rules and classification scores (torch-free).

#include <gtest/gtest.h>

#include <set>

#include "core/fs.h"
#include "estimator_fixtures.h"
#include "test_util.h"
#include "train/classification.h"
#include "train/run_folder.h"
#include "train/split.h"

namespace craft {
namespace {

std::vector<std::string> names_of(int n) {
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) names.push_back("episode_" + std::to_string(1000 + i) + ".hdf5");
  return names;
}

TEST(Split, StratifiedDisjointAndSeeded) {
  const auto names = names_of(200);
  std::vector<std::string> strata;
  for (int i = 0; i < 200; ++i) strata.push_back(i % 2 ? "insufficient" : "sufficient");
  const EpisodeSplit split = split_episodes(names, strata, 0.2, 7);
  EXPECT_EQ(split.train.size(), 160u);
  EXPECT_EQ(split.val.size(), 40u);
  std::set<std::string> train(split.train.begin(), split.train.end());
  int val_insufficient = 0;
  for (const auto& v : split.val) {
    EXPECT_EQ(train.count(v), 0u) << v << " is on both sides";
    const int index = std::stoi(v.substr(8, 4)) - 1000;
    val_insufficient += index % 2;
  }
  EXPECT_EQ(val_insufficient, 20);  // 20 % of each torque condition
  EXPECT_EQ(split_episodes(names, strata, 0.2, 7).val, split.val);
  EXPECT_NE(split_episodes(names, strata, 0.2, 8).val, split.val);
  // The input order does not matter.
  auto reversed_names = names;
  auto reversed_strata = strata;
  std::reverse(reversed_names.begin(), reversed_names.end());
  std::reverse(reversed_strata.begin(), reversed_strata.end());
  EXPECT_EQ(split_episodes(reversed_names, reversed_strata, 0.2, 7).val, split.val);
}

TEST(Split, SmallStrataKeepTraining) {
  const EpisodeSplit split = split_episodes({"a", "b", "c"}, {"x", "x", "y"}, 0.9, 0);
  EXPECT_EQ(split.val.size(), 1u);  // x sends one of two; y's only episode stays in training
  EXPECT_EQ(split.train.size(), 2u);
}

TEST(Split, RoundTripAndOverlapRefused) {
  const test::TempDir scratch("split");
  const std::string& dir = scratch.path();
  EpisodeSplit split = split_episodes(names_of(10), std::vector<std::string>(10, ""), 0.2, 1);
  write_split(dir + "/split.json", split);
  const EpisodeSplit read = read_split(dir + "/split.json");
  EXPECT_EQ(read.train, split.train);
  EXPECT_EQ(read.val, split.val);
  split.val.push_back(split.train.front());
  EXPECT_THROW(split.validate(), Error);
  write_json_atomic(dir + "/bad.json", to_json(split));
  EXPECT_THROW(read_split(dir + "/bad.json"), Error);
}

TEST(RunFolder, RefusesExistingFilesUnlessResume) {
  const test::TempDir scratch("run");
  const std::string& dir = scratch.path();
  EXPECT_EQ(prepare_run_folder(dir + "/new", false), dir + "/new");
  EXPECT_NO_THROW(prepare_run_folder(dir + "/new", false));  // empty is fine
  write_file_atomic(dir + "/new/config.json", "{}");
  try {
    prepare_run_folder(dir + "/new", false);
    FAIL() << "a non-empty run folder was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out_dir: expected a new or empty run folder"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(prepare_run_folder(dir + "/new", true), Error);  // no last.pt
  write_file_atomic(dir + "/new/last.pt", "x");
  EXPECT_NO_THROW(prepare_run_folder(dir + "/new", true));
}

TEST(RunFolder, MetricsLogKeepsLinesUpToTheCheckpoint) {
  const test::TempDir scratch("metrics");
  const std::string& dir = scratch.path();
  {
    MetricsLog log(dir + "/metrics.jsonl");
    for (int s = 1; s <= 5; ++s) log.append({{"step", s}, {"epoch", 1}, {"loss", 1.0 / s}});
  }
  MetricsLog resumed(dir + "/metrics.jsonl", 3);
  EXPECT_EQ(resumed.records().size(), 3u);
  resumed.append({{"step", 4}, {"epoch", 1}, {"loss", 0.2}});
  EXPECT_EQ(read_metrics(dir + "/metrics.jsonl").size(), 4u);
}

TEST(RunFolder, ConfigDifferencesNamesDottedKeys) {
  const Json a = {{"train", {{"steps", 10}, {"lr", 0.1}}}, {"model", {{"type", "x"}}}};
  Json b = a;
  b["train"]["steps"] = 20;
  b["data"] = {{"seed", 1}};
  EXPECT_EQ(config_differences(a, b), (std::vector<std::string>{"data", "train.steps"}));
}

TEST(Classification, PaperTable1CwtCnn) {
  // Table 1(b) of the paper: accuracy 94.9 %, failure recall 96.2 %, precision 97.6 %.
  ConfusionMatrix m(affordance_names());
  const int64_t counts[3][3] = {{134, 5, 4}, {7, 129, 1}, {8, 0, 200}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int64_t k = 0; k < counts[i][j]; ++k) m.add(i, j);
    }
  }
  EXPECT_EQ(m.total(), 488);
  EXPECT_NEAR(m.accuracy(), 0.949, 5e-4);
  EXPECT_NEAR(m.recall(2), 0.962, 5e-4);
  EXPECT_NEAR(m.precision(2), 0.976, 5e-4);
  const Json j = classification_json(m);
  EXPECT_EQ(j.at("confusion")[2][0].get<int64_t>(), 8);
  EXPECT_EQ(j.at("labels")[0].get<std::string>(), "no-contact");
  const std::string table = confusion_table_text(m, "CWT+CNN");
  EXPECT_NE(table.find("*200*"), std::string::npos) << table;
  const test::TempDir scratch("png");
  const std::string& dir = scratch.path();
  write_confusion_png(dir + "/confusion.png", m, "CWT+CNN");
  EXPECT_GT(read_file(dir + "/confusion.png").size(), 1000u);
}

TEST(Classification, EmptyClassesScoreZero) {
  ConfusionMatrix m(affordance_names());
  m.add(0, 0);
  EXPECT_DOUBLE_EQ(m.precision(2), 0.0);
  EXPECT_DOUBLE_EQ(m.recall(2), 0.0);
  EXPECT_DOUBLE_EQ(m.accuracy(), 1.0);
}

}  // namespace
}  // namespace craft

namespace craft {
namespace {

TEST(ResumeChanges, OnlyLoopLengthsAndComputeMayChange) {
  const Json saved =
      Json::parse(R"({"train": {"steps": 10, "lr": 0.1}, "compute": {"threads": 1}})");
  Json more = saved;
  more["train"]["steps"] = 20;
  more["compute"]["threads"] = 2;
  EXPECT_NO_THROW(check_resume_changes(saved, more, "c.json", "run/config.json"));
  Json other = saved;
  other["train"]["lr"] = 0.2;
  try {
    check_resume_changes(saved, other, "c.json", "run/config.json");
    FAIL() << "a changed learning rate was accepted on resume";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("c.json: expected the settings of run/config.json on resume"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("found changes to train.lr"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace craft
