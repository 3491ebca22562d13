// Episode split, run folder rules and classification scores (torch-free).

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <set>

#include "core/fs.h"
#include "core/interrupt.h"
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
  const train::EpisodeSplit split = train::split_episodes(names, strata, 0.2, 7);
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
  EXPECT_EQ(train::split_episodes(names, strata, 0.2, 7).val, split.val);
  EXPECT_NE(train::split_episodes(names, strata, 0.2, 8).val, split.val);
  // The input order does not matter.
  auto reversed_names = names;
  auto reversed_strata = strata;
  std::reverse(reversed_names.begin(), reversed_names.end());
  std::reverse(reversed_strata.begin(), reversed_strata.end());
  EXPECT_EQ(train::split_episodes(reversed_names, reversed_strata, 0.2, 7).val, split.val);
}

TEST(Split, SmallStrataKeepTraining) {
  const train::EpisodeSplit split = train::split_episodes({"a", "b", "c"}, {"x", "x", "y"}, 0.9, 0);
  EXPECT_EQ(split.val.size(), 1u);  // x sends one of two; y's only episode stays in training
  EXPECT_EQ(split.train.size(), 2u);
}

TEST(Split, RoundTripAndOverlapRefused) {
  const test::TempDir scratch("split");
  const std::string& dir = scratch.path();
  train::EpisodeSplit split =
      train::split_episodes(names_of(10), std::vector<std::string>(10, ""), 0.2, 1);
  train::write_split(dir + "/split.json", split);
  const train::EpisodeSplit read = train::read_split(dir + "/split.json");
  EXPECT_EQ(read.train, split.train);
  EXPECT_EQ(read.val, split.val);
  split.val.push_back(split.train.front());
  EXPECT_THROW(split.validate(), Error);
  write_json_atomic(dir + "/bad.json", to_json(split));
  EXPECT_THROW(train::read_split(dir + "/bad.json"), Error);
}

TEST(Split, FewEpisodesHoldOutOneAndSayIt) {
  // 4 episodes x 0.2 rounds to none; one of each condition is held out, and the note says so.
  const train::EpisodeSplit split =
      train::split_episodes(names_of(4), {"s", "s", "i", "i"}, 0.2, 3);
  ASSERT_EQ(split.val.size(), 2u);
  EXPECT_EQ(split.train.size(), 2u);
  const int first = std::stoi(split.val[0].substr(8, 4)),
            second = std::stoi(split.val[1].substr(8, 4));
  EXPECT_LT(first, 1002);  // one "s" (episodes 1000, 1001) and one "i" (1002, 1003)
  EXPECT_GE(second, 1002);
  EXPECT_NE(split.note.find("no validation episode of i, s; holding out one episode of each"),
            std::string::npos)
      << split.note;
  // 3 + 2 episodes at 0.2: the 2 would send none, and send one.
  const train::EpisodeSplit five =
      train::split_episodes(names_of(5), {"s", "s", "s", "i", "i"}, 0.2, 3);
  EXPECT_EQ(five.val.size(), 2u);
  EXPECT_NE(five.note.find("of i;"), std::string::npos) << five.note;
  // Strata of one episode each: the first is held out.
  const train::EpisodeSplit alone = train::split_episodes(names_of(3), {"a", "b", "c"}, 0.2, 3);
  EXPECT_EQ(alone.val.size(), 1u);
  EXPECT_NE(alone.note.find("alone in its torque condition"), std::string::npos) << alone.note;
  EXPECT_TRUE(train::split_episodes(names_of(10), std::vector<std::string>(10, ""), 0.2, 3)
                  .note.empty());  // the fraction held out two: nothing to say
  // val_fraction 0 asks for no validation: none is held out.
  EXPECT_TRUE(
      train::split_episodes(names_of(4), std::vector<std::string>(4, ""), 0.0, 3).val.empty());
}

TEST(RunFolder, RefusesExistingFilesUnlessResume) {
  const test::TempDir scratch("run");
  const std::string dir = scratch.path() + "/new";
  EXPECT_EQ(train::prepare_run_folder(dir, false), dir);
  EXPECT_FALSE(path_exists(dir));  // nothing is made before the run commits
  make_dirs(dir);
  EXPECT_NO_THROW(train::prepare_run_folder(dir, false));  // empty is fine
  write_file_atomic(dir + "/config.json", "{}");
  EXPECT_EQ(train::run_folder_state(dir), train::RunFolderState::kNeverStepped);
  EXPECT_NO_THROW(train::prepare_run_folder(dir, false));  // a run that never stepped starts again
  EXPECT_THROW(train::prepare_run_folder(dir, true), Error);  // ... and has nothing to resume
  write_file_atomic(dir + "/last.pt", "x");
  EXPECT_EQ(train::run_folder_state(dir), train::RunFolderState::kHasRun);
  try {
    train::prepare_run_folder(dir, false);
    FAIL() << "a run with a checkpoint was started again";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("found a run in " + dir + " at step 0"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("--resume continues it"), std::string::npos);
  }
  EXPECT_NO_THROW(train::prepare_run_folder(dir, true));
  const std::string other = scratch.path() + "/other";
  make_dirs(other);
  write_file_atomic(other + "/notes.txt", "mine");
  try {
    train::prepare_run_folder(other, false);
    FAIL() << "a folder of other files was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("that are not a run's"), std::string::npos) << e.what();
  }
}

TEST(RunFolder, ANewRunAppearsOnlyWhenCommitted) {
  const test::TempDir scratch("run");
  const std::string dir = scratch.path() + "/runs/R";  // runs/ does not exist yet
  {
    train::RunStart start = train::open_run(dir, false);
    EXPECT_NE(start.dir, dir);
    write_file_atomic(start.config_path, "{}");
    EXPECT_FALSE(path_exists(dir));
  }  // a start that fails before committing
  EXPECT_FALSE(path_exists(scratch.path() + "/runs")) << "a failed start left folders";
  // A run that never stepped is replaced by the new one.
  make_dirs(dir);
  write_file_atomic(dir + "/config.json", "{\"old\": true}");
  train::RunStart start = train::open_run(dir + "/", false);
  write_file_atomic(start.config_path, "{}");
  train::commit_run(start);
  EXPECT_EQ(start.dir, dir + "/");
  EXPECT_EQ(load_json_file(dir + "/config.json"), Json::object());
  for (const auto& entry : std::filesystem::directory_iterator(scratch.path() + "/runs")) {
    EXPECT_EQ(entry.path().filename(), "R") << "a staging folder was left";
  }
}

TEST(RunFolder, AStopSignalBeforeTheFirstStepKeepsNothing) {
  const test::TempDir scratch("run");
  const std::string dir = scratch.path() + "/R";
  install_stop_handlers();
  std::raise(SIGINT);
  try {
    train::RunStart start = train::open_run(dir, false);
    train::commit_run(start);
    FAIL() << "a run interrupted before its first step was committed";
  } catch (const InterruptedError& e) {
    EXPECT_EQ(e.signal(), SIGINT);
    EXPECT_NE(std::string(e.what()).find("was not created"), std::string::npos) << e.what();
  }
  clear_stop_signal();
  EXPECT_FALSE(path_exists(dir));
  EXPECT_TRUE(std::filesystem::is_empty(scratch.path()));
}

TEST(RunFolder, MetricsLogKeepsLinesUpToTheCheckpoint) {
  const test::TempDir scratch("metrics");
  const std::string& dir = scratch.path();
  {
    train::MetricsLog log(dir + "/metrics.jsonl");
    for (int s = 1; s <= 5; ++s) log.append({{"step", s}, {"epoch", 1}, {"loss", 1.0 / s}});
  }
  train::MetricsLog resumed(dir + "/metrics.jsonl", 3);
  EXPECT_EQ(resumed.records().size(), 3u);
  resumed.append({{"step", 4}, {"epoch", 1}, {"loss", 0.2}});
  EXPECT_EQ(train::read_metrics(dir + "/metrics.jsonl").size(), 4u);
}

TEST(RunFolder, ConfigDifferencesNamesDottedKeys) {
  const Json a = {{"train", {{"steps", 10}, {"lr", 0.1}}}, {"model", {{"type", "x"}}}};
  Json b = a;
  b["train"]["steps"] = 20;
  b["data"] = {{"seed", 1}};
  EXPECT_EQ(train::config_differences(a, b), (std::vector<std::string>{"data", "train.steps"}));
}

TEST(Classification, PaperTable1CwtCnn) {
  // Table 1(b) of the paper: accuracy 94.9 %, failure recall 96.2 %, precision 97.6 %.
  train::ConfusionMatrix m(affordance_names());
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
  const Json j = train::classification_json(m);
  EXPECT_EQ(j.at("confusion")[2][0].get<int64_t>(), 8);
  EXPECT_EQ(j.at("labels")[0].get<std::string>(), "no-contact");
  const std::string table = train::confusion_table_text(m, "CWT+CNN");
  EXPECT_NE(table.find("*200*"), std::string::npos) << table;
  const test::TempDir scratch("png");
  const std::string& dir = scratch.path();
  train::write_confusion_png(dir + "/confusion.png", m, "CWT+CNN");
  EXPECT_GT(read_file(dir + "/confusion.png").size(), 1000u);
}

TEST(Classification, EmptyClassesScoreZero) {
  train::ConfusionMatrix m(affordance_names());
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
  EXPECT_NO_THROW(train::check_resume_changes(saved, more, "c.json", "run/config.json"));
  Json other = saved;
  other["train"]["lr"] = 0.2;
  try {
    train::check_resume_changes(saved, other, "c.json", "run/config.json");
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
