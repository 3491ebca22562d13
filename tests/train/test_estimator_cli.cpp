// craft train / eval / sweep end to end on synthetic HDF5 episodes (real files, real
// transforms, real training loop), plus the error paths a user meets first.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/fs.h"
#include "estimator_fixtures.h"
#include "test_util.h"
#include "train/run_folder.h"

namespace craft {
namespace {

struct CliResult {
  int code = -1;
  std::string output;
};

CliResult run_cli(const std::string& args) {
  const std::string command = std::string(CRAFT_CLI_PATH) + " -q " + args + " 2>&1";
  CliResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class EstimatorCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::TempDir("estimator-cli");
    root_ = scratch_->path();
    test::write_synthetic_dataset(root_ + "/data", 6);
    for (const char* model : {"cwt_cnn", "seq_mlp"}) {
      write_file_atomic(root_ + "/" + model + ".json", test::tiny_estimator_config(model));
    }
  }
  static void TearDownTestSuite() {
    delete scratch_;
    scratch_ = nullptr;
  }
  static test::TempDir* scratch_;
  static std::string root_;
};
test::TempDir* EstimatorCli::scratch_ = nullptr;
std::string EstimatorCli::root_;

TEST_F(EstimatorCli, CwtCnnTrainsAndEvaluates) {
  const std::string run = root_ + "/run-cnn";
  const CliResult train =
      run_cli("train --config " + root_ + "/cwt_cnn.json --data " + root_ + "/data --out " + run);
  ASSERT_EQ(train.code, 0) << train.output;
  for (const char* f :
       {"config.json", "run.json", "split.json", "metrics.jsonl", "last.pt", "best.pt"}) {
    EXPECT_TRUE(path_exists(run + "/" + f)) << f;
  }
  // The resolved config carries every default, so it alone reproduces the run.
  const Json config = load_json_file(run + "/config.json");
  EXPECT_EQ(config.at("train").at("seed").get<int64_t>(), 5);
  EXPECT_TRUE(config.at("signals").contains("aggregation"));
  // No episode on both sides, and both torque conditions held out.
  const Json split = load_json_file(run + "/split.json");
  std::set<std::string> train_set;
  for (const auto& name : split.at("train")) train_set.insert(name.get<std::string>());
  EXPECT_EQ(split.at("val").size(), 4u);  // round(6 * 0.25) = 2 per condition
  int odd = 0;
  for (const auto& name : split.at("val")) {
    EXPECT_EQ(train_set.count(name.get<std::string>()), 0u);
    odd += std::stoi(name.get<std::string>().substr(8, 3)) % 2;
  }
  EXPECT_EQ(odd, 2);
  const auto metrics = train::read_metrics(run + "/metrics.jsonl");
  ASSERT_FALSE(metrics.empty());
  bool saw_validation = false;
  for (const auto& m : metrics) {
    EXPECT_TRUE(m.contains("step") && m.contains("epoch") && m.contains("loss")) << m.dump();
    saw_validation |= m.contains("val_accuracy");
  }
  EXPECT_TRUE(saw_validation);

  const CliResult eval = run_cli("eval --run " + run);
  ASSERT_EQ(eval.code, 0) << eval.output;
  EXPECT_NE(eval.output.find("True \\ Pred"), std::string::npos) << eval.output;
  const Json e = load_json_file(run + "/eval.json");
  EXPECT_EQ(e.at("model").get<std::string>(), "cwt_cnn");
  EXPECT_EQ(e.at("labels"), Json({"no-contact", "success", "failure"}));
  EXPECT_EQ(e.at("confusion").size(), 3u);
  EXPECT_GT(e.at("accuracy").get<double>(), 0.8) << e.dump(2);  // chance is 1/3
  EXPECT_GT(e.at("recall").at("failure").get<double>(), 0.8) << e.dump(2);
  EXPECT_GT(e.at("num_samples").get<int64_t>(), 50);
  EXPECT_GT(e.at("num_params").get<int64_t>(), 1000);
  EXPECT_TRUE(path_exists(run + "/confusion.png"));
  const Json& online = e.at("online");
  EXPECT_EQ(online.at("num_failure_onsets").get<int64_t>(), 2);
  EXPECT_GT(online.at("failure_detection_rate").get<double>(), 0.99) << online.dump(2);
  EXPECT_TRUE(online.contains("false_failure_alarms_per_min"));
}

TEST_F(EstimatorCli, EvalScoresEveryEpisodeOfATestFolder) {
  // A published test split: episodes the run never saw, scored as they are (issue 45).
  const std::string run = root_ + "/run-test-folder", test_dir = root_ + "/test-folder";
  const CliResult train = run_cli("train --config " + root_ + "/cwt_cnn.json --data " + root_ +
                                  "/data --out " + run + " --set train.epochs=3");
  ASSERT_EQ(train.code, 0) << train.output;
  make_dirs(test_dir);
  test::SyntheticEpisodeSpec spec;
  for (int i = 0; i < 3; ++i) {
    spec.failure = i != 0;
    spec.seed = static_cast<uint64_t>(100 + i);
    datasets::write_episode(test_dir + "/cycle_" + std::to_string(i) + ".hdf5",
                            test::synthetic_episode(spec));
  }
  const CliResult eval = run_cli("eval --run " + run + " --test " + test_dir);
  ASSERT_EQ(eval.code, 0) << eval.output;
  EXPECT_NE(eval.output.find("test episodes"), std::string::npos) << eval.output;
  Json e = load_json_file(run + "/eval.json");
  EXPECT_EQ(e.at("data_dir").get<std::string>(), test_dir);
  EXPECT_EQ(e.at("num_episodes").get<int64_t>(), 3);
  EXPECT_NE(e.at("episodes").get<std::string>().find("test set"), std::string::npos);
  EXPECT_EQ(e.at("online").at("num_failure_onsets").get<int64_t>(), 2) << e.dump(2);

  // A test folder without a class says so on the accuracy line.
  const std::string one_class = root_ + "/test-one-class";
  make_dirs(one_class);
  spec.failure = false;
  datasets::write_episode(one_class + "/cycle_0.hdf5", test::synthetic_episode(spec));
  const CliResult partial = run_cli("eval --run " + run + " --test " + one_class);
  ASSERT_EQ(partial.code, 0) << partial.output;
  EXPECT_NE(partial.output.find("samples; no samples of failure)"), std::string::npos)
      << partial.output;
  EXPECT_NE(partial.output.find("failure      recall - (no samples)"), std::string::npos)
      << partial.output;
  EXPECT_EQ(run_cli("eval --run " + run + " --test " + one_class + " --data " + root_).code, 2);
}

TEST_F(EstimatorCli, SeqMlpTrainsAboveChance) {
  const std::string run = root_ + "/run-mlp";
  const CliResult train = run_cli("train --config " + root_ + "/seq_mlp.json --data " + root_ +
                                  "/data --out " + run + " --set train.epochs=10");
  ASSERT_EQ(train.code, 0) << train.output;
  EXPECT_EQ(load_json_file(run + "/config.json").at("train").at("epochs").get<int64_t>(), 10);
  const CliResult eval = run_cli("eval --run " + run + " --no-online");
  ASSERT_EQ(eval.code, 0) << eval.output;
  const Json e = load_json_file(run + "/eval.json");
  EXPECT_EQ(e.at("model").get<std::string>(), "seq_mlp");
  EXPECT_GT(e.at("accuracy").get<double>(), 0.6) << e.dump(2);
  EXPECT_FALSE(e.contains("online"));
}

/// Trains `config` with `sets` on timestamped synthetic episodes of `spec` (`per_condition` of
/// each torque) in `root`/data-`name`, evaluates the run, and returns its held-out accuracy.
double synthetic_accuracy(const std::string& root, const std::string& name,
                          test::SyntheticEpisodeSpec spec, int per_condition,
                          const std::string& config, const std::string& sets,
                          const std::string& eval_flags = "") {
  spec.timestamps = true;
  const std::string data = root + "/data-" + name, run = root + "/run-" + name;
  if (!path_exists(data)) test::write_synthetic_dataset(data, per_condition, spec);
  const CliResult train =
      run_cli("train --config " + config + " --data " + data + " --out " + run + " " + sets);
  EXPECT_EQ(train.code, 0) << train.output;
  const CliResult eval = run_cli("eval --run " + run + " " + eval_flags);
  EXPECT_EQ(eval.code, 0) << eval.output;
  return train.code || eval.code ? 0.0
                                 : load_json_file(run + "/eval.json").at("accuracy").get<double>();
}

test::SyntheticEpisodeSpec at_rate(double rate_hz) {
  test::SyntheticEpisodeSpec spec;
  spec.tactile_rate_hz = rate_hz;
  return spec;
}

TEST_F(EstimatorCli, OtherTactileRateWithTimestamps) {
  // A "real robot": 500 Hz tactile with timestamps; every length in the config is in seconds.
  EXPECT_GT(synthetic_accuracy(root_, "500hz", at_rate(500.0), 4, root_ + "/cwt_cnn.json",
                               "--set data.val_fraction=0.25"),
            0.7);
}

TEST_F(EstimatorCli, LowRatesTrainWithTheBandsThatCraftTrainSuggests) {
  // 50 and 100 Hz (a tool's torque): the default bands stop at Nyquist, and the error's
  // suggestion, pasted as it is, trains (issue 45).
  for (const double rate : {50.0, 100.0}) {
    const std::string tag = std::to_string(static_cast<int>(rate));
    const std::string data = root_ + "/data-low-" + tag, run = root_ + "/run-low-" + tag;
    test::SyntheticEpisodeSpec spec = at_rate(rate);
    spec.timestamps = true;
    test::write_synthetic_dataset(data, 2, spec);
    const std::string common = "train --config " + root_ + "/cwt_cnn.json --data " + data +
                               " --set signals.image_width=5 signals.frame_length_s=0.1"
                               " signals.cwt_window_s=0.8 train.epochs=1";
    const CliResult refused = run_cli(common + " --out " + run);
    ASSERT_EQ(refused.code, 1) << refused.output;
    const size_t at = refused.output.find("--set signals.ra1_low_hz=");
    ASSERT_NE(at, std::string::npos) << refused.output;
    EXPECT_NE(refused.output.find("the lowest rate is " + tag + " Hz"), std::string::npos)
        << refused.output;
    const std::string suggested =
        refused.output.substr(at + 6, refused.output.find(" (docs/", at) - at - 6);
    const CliResult trained = run_cli(common + " --out " + run + " --set " + suggested);
    EXPECT_EQ(trained.code, 0) << suggested << "\n" << trained.output;
  }
}

TEST_F(EstimatorCli, ShippedConfigTrainsAt833HzAsItIs) {
  // 833 Hz gives 213 samples per 0.256 s frame, which no width-16 frame of FFT-friendly
  // columns fits; the transform chooses the frame (192 samples), the user changes nothing.
  EXPECT_GT(synthetic_accuracy(
                root_, "833hz", at_rate(833.0), 3,
                std::string(CRAFT_SOURCE_DIR) + "/configs/estimator_cwt_cnn.json",
                "--set train.epochs=4 --set train.warmup_steps=0 --set data.windows_per_class=200",
                "--no-online"),
            0.7);
}

/// The fraction of a replay trace's steps (craft_runtime_replay --trace) whose z is `labels`'.
double trace_agreement(const std::string& trace, const std::vector<uint8_t>& labels) {
  std::istringstream in(read_file(trace));
  std::string line;
  std::getline(in, line);  // header: step,time_s,mode,z,...
  int64_t agree = 0, total = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    const auto step = static_cast<size_t>(std::stoll(cells.at(0)));
    agree += std::stoi(cells.at(3)) == labels.at(step) ? 1 : 0;
    ++total;
  }
  return total ? static_cast<double>(agree) / static_cast<double>(total) : 0.0;
}

TEST_F(EstimatorCli, OtherSkinsTrainEvaluateExportAndReplay) {
  struct Skin {
    const char* name;
    double rate_hz;
    int64_t sensors, taxels, axes;
    const char* sets;
    int64_t channels;  ///< G groups x 2 bands x 4 frames
  };
  const Skin skins[] = {
      {"vibration-1x1-2khz", 2000.0, 1, 1, 1, "", 8},
      {"anyskin-1x5x3-400hz", 400.0, 1, 5, 3,
       "--set signals.ra2_high_hz=180 --set signals.ra_source=axes", 24},
      {"paper-2x5-1khz", 1000.0, 2, 5, 1, "", 16},
      {"xela-2x16x3-1khz", 1000.0, 2, 16, 3, "--set signals.ra_source=axes", 48},
  };
  for (const Skin& k : skins) {
    SCOPED_TRACE(k.name);
    test::SyntheticEpisodeSpec spec = at_rate(k.rate_hz);
    spec.sensors = k.sensors;
    spec.taxels = k.taxels;
    spec.axes = k.axes;
    spec.joints = 16;  // the simulator's joints, which an exported bundle takes
    EXPECT_GT(synthetic_accuracy(root_, k.name, spec, 2, root_ + "/cwt_cnn.json", k.sets), 0.8);
    const std::string run = root_ + "/run-" + k.name, bundle = root_ + "/bundle-" + k.name;
    const Json record = load_json_file(run + "/run.json");
    EXPECT_EQ(record.at("sample_shape").at(0).get<int64_t>(), k.channels) << record.dump(2);
    EXPECT_EQ(record.at("tactile_geometry").at("taxels").get<int64_t>(), k.taxels);
    EXPECT_EQ(record.at("tactile_geometry").at("axes").get<int64_t>(), k.axes);
    const CliResult exported = run_cli("export --estimator " + run + " --out " + bundle);
    ASSERT_EQ(exported.code, 0) << exported.output;
    // A fresh failure episode, seen by no training, through the robot runtime: z follows its
    // labels.
    spec.failure = true;
    spec.seed = 99;
    const std::string episode = root_ + "/fresh-" + k.name + ".hdf5";
    datasets::write_episode(episode, test::synthetic_episode(spec));
    const std::string trace = bundle + "/trace.csv";
    const test::CommandResult replay = test::run_command(
        std::string(CRAFT_REPLAY_PATH) + " " + bundle + " " + episode + " --trace " + trace);
    ASSERT_EQ(replay.exit_code, 0) << replay.err;
    EXPECT_GT(trace_agreement(trace, datasets::read_episode(episode).labels), 0.6) << replay.out;
  }
  // An episode of another skin is refused, both shapes named.
  const test::CommandResult mismatch =
      test::run_command(std::string(CRAFT_REPLAY_PATH) + " " + root_ + "/bundle-xela-2x16x3-1khz " +
                        root_ + "/data-anyskin-1x5x3-400hz/episode_000.hdf5");
  EXPECT_EQ(mismatch.exit_code, 1);
  EXPECT_NE(mismatch.err.find("/observations/tactile: expected [N, 2, 16, 3] samples (the "
                              "bundle's skin), found [1600, 1, 5, 3]"),
            std::string::npos)
      << mismatch.err;
}

TEST_F(EstimatorCli, ADatasetOfTwoSkinsIsRefusedNamingTheFiles) {
  const std::string data = root_ + "/data-mixed";
  test::write_synthetic_dataset(data, 1);
  Episode anyskin = test::synthetic_episode({});
  anyskin.tactile = NdArray<float>({anyskin.tactile.dim(0), 1, 5, 3}, 40.0f);
  datasets::write_episode(data + "/episode_900.hdf5", anyskin);
  const CliResult r = run_cli("train --config " + root_ + "/cwt_cnn.json --data " + data +
                              " --out " + root_ + "/run-mixed");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(data + ": expected one tactile geometry in the dataset, found 2"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("1 sensor (sensor_0) x 5 taxels, 3 axes, taxels within x [-5, 5], y "
                          "[-5, 5] mm: episode_900.hdf5"),
            std::string::npos)
      << r.output;
}

TEST_F(EstimatorCli, SweepShardsAndMerge) {
  const std::string sweep = root_ + "/sweep.json";
  write_file_atomic(sweep, R"({
    "variants": [{"name": "cnn", "config": "cwt_cnn.json"},
                 {"name": "mlp", "config": "seq_mlp.json", "set": ["train.epochs=4"]}],
    "seeds": [0, 1],
    "set": ["train.epochs=3"]
  })");
  const std::string out = root_ + "/sweep-out";
  for (const char* shard : {"0/2", "1/2"}) {
    const CliResult r = run_cli("sweep --config " + sweep + " --data " + root_ + "/data --out " +
                                out + " --shard " + shard);
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const CliResult merge = run_cli("sweep --config " + sweep + " --out " + out + " --merge");
  ASSERT_EQ(merge.code, 0) << merge.output;
  const Json summary = load_json_file(out + "/summary.json");
  EXPECT_TRUE(summary.at("missing").empty()) << summary.dump(2);
  EXPECT_TRUE(summary.at("same_split").get<bool>());
  ASSERT_EQ(summary.at("variants").size(), 2u);
  for (const auto& v : summary.at("variants")) {
    EXPECT_EQ(v.at("seeds").size(), 2u);
    EXPECT_GT(v.at("accuracy").at("mean").get<double>(), 0.5) << v.dump(2);
  }
  EXPECT_EQ(
      load_json_file(out + "/runs/mlp-seed1/config.json").at("train").at("epochs").get<int64_t>(),
      4);
  EXPECT_NE(read_file(out + "/summary.md").find("| cnn |"), std::string::npos);
  const CliResult bad =
      run_cli("sweep --config " + sweep + " --out " + out + " --shard 2/2 --data x");
  EXPECT_EQ(bad.code, 2) << bad.output;
}

}  // namespace
}  // namespace craft
