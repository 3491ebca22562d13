// craft label on the simulator's episodes, for each skin it serves: the onsets it finds from the
// outcomes alone against the simulator's own labels, which know when the bit engaged.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/fs.h"
#include "datasets/episode.h"
#include "test_util.h"

namespace craft {
namespace {

int64_t first_contact_step(const std::vector<uint8_t>& labels) {
  const auto it = std::find_if(labels.begin(), labels.end(), [](uint8_t l) { return l != 0; });
  return it == labels.end() ? -1 : static_cast<int64_t>(it - labels.begin());
}

/// Generates 4 episodes with `sim_config` ("" = the default skin), labels a copy from the torque
/// conditions (sufficient: success) and returns the onset errors in ms.
std::vector<double> onset_errors_ms(const test::TempDir& dir, const std::string& name,
                                    const std::string& sim_config) {
  const std::string sim = dir.file(name), labelled = dir.file(name + "-labelled");
  const std::string config = sim_config.empty()
                                 ? std::string()
                                 : " --config " + std::string(CRAFT_SOURCE_DIR) + "/" + sim_config;
  const auto generated = test::run_craft("-q generate --out " + sim +
                                         " --episodes 4 --no-images --workers 2 --seed 4"
                                         " --set episode_s=5" +
                                         config);
  EXPECT_EQ(generated.exit_code, 0) << generated.err;
  make_dirs(labelled);
  std::string csv = "episode,outcome\n";
  for (const std::string& file : datasets::list_episode_files(sim)) {
    const Episode e = datasets::read_episode(file);
    const std::string base = std::filesystem::path(file).filename().string();
    datasets::write_episode(labelled + "/" + base, e);
    csv += base + "," + (e.torque_condition == "sufficient" ? "success" : "failure") + "\n";
  }
  write_file_atomic(dir.file(name + ".csv"), csv);
  const auto refused =
      test::run_craft("label " + labelled + " --outcomes " + dir.file(name + ".csv"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("labels that craft label did not make (--overwrite replaces them)"),
            std::string::npos)
      << refused.err;
  const auto label = test::run_craft("-q label " + labelled + " --outcomes " +
                                     dir.file(name + ".csv") + " --overwrite");
  EXPECT_EQ(label.exit_code, 0) << label.err;
  EXPECT_NE(label.out.find("4 episodes labelled (2 success, 2 failure)"), std::string::npos)
      << label.out;
  std::vector<double> errors;
  for (const std::string& file : datasets::list_episode_files(sim)) {
    const Episode truth = datasets::read_episode(file);
    const Episode made =
        datasets::read_episode(labelled + "/" + std::filesystem::path(file).filename().string());
    const int64_t t = first_contact_step(truth.labels), m = first_contact_step(made.labels);
    EXPECT_GE(m, 0) << name << " " << file << ": no onset found";
    errors.push_back(1000.0 * static_cast<double>(m - t) / truth.control_rate_hz);
    const uint8_t outcome = truth.torque_condition == "sufficient" ? 1 : 2;
    EXPECT_EQ(made.labels.back(), outcome) << file;
  }
  const auto inspect = test::run_craft("inspect " + labelled);
  EXPECT_NE(inspect.out.find("made by craft label from " + name + ".csv"), std::string::npos)
      << inspect.out;
  return errors;
}

TEST(LabelCli, OnsetsMatchTheSimulatorsLabelsOnEverySkin) {
  test::TempDir dir("label-cli");
  const std::vector<std::pair<std::string, std::string>> skins = {
      {"paper", ""},
      {"anyskin", "configs/skins/sim_anyskin_1x5x3_400hz.json"},
      {"xela", "configs/skins/sim_xela_2x16x3_1khz.json"}};
  for (const auto& [name, config] : skins) {
    const std::vector<double> errors = onset_errors_ms(dir, name, config);
    double worst = 0.0, sum = 0.0;
    for (const double e : errors) {
      worst = std::max(worst, std::fabs(e));
      sum += std::fabs(e);
    }
    // The onset error the issue asks for, printed for the record: 0-60 ms at 50 Hz control.
    std::printf("%s skin: onset error mean %.0f ms, worst %.0f ms over %zu episodes\n",
                name.c_str(), errors.empty() ? 0.0 : sum / static_cast<double>(errors.size()),
                worst, errors.size());
    EXPECT_LE(worst, 80.0) << name;  // 4 control steps
  }
}

TEST(LabelCli, UsageAndDataErrors) {
  test::TempDir dir("label-cli");
  // Without --outcomes, each file's recorded outcome (Recorder::close) is the outcome.
  test::write_episodes(dir.file("data"), 2, 60, false);
  auto r = test::run_craft("label " + dir.file("data"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("2 episodes recorded no outcome (attribute outcome): episode_0.hdf5, "
                       "episode_1.hdf5; give every episode's outcome with --outcomes FILE.csv"),
            std::string::npos)
      << r.err;
  test::write_episodes(dir.file("data"), 2, 60, false, [](Episode& ep) { ep.outcome = "failure"; });
  r = test::run_craft("-q label " + dir.file("data") + " --overwrite");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Episode labelled = datasets::read_episode(dir.file("data/episode_1.hdf5"));
  EXPECT_EQ(labelled.outcome, "failure");
  EXPECT_EQ(labelled.labels.size(), 60u);
  EXPECT_NE(labelled.labels_source.find("craft label from the recorded outcomes"),
            std::string::npos)
      << labelled.labels_source;
  write_file_atomic(dir.file("o.csv"), "episode_000000.hdf5,success\n");
  r = test::run_craft("label " + dir.path() + " --outcomes " + dir.file("o.csv") + " --hold-s 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("hold_s"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace craft
