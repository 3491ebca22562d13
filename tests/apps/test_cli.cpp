// The craft CLI's contract: exit codes, error format, help, and `craft inspect`.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/config.h"
#include "datasets/episode.h"
#include "rollout/closed_loop.h"
#include "sim/generate.h"
#include "test_util.h"

namespace craft {
namespace {

using test::run_craft;
using test::TempDir;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Cli, HelpListsEverySubcommand) {
  const auto r = run_craft("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* command : {"generate", "inspect", "train", "eval", "sweep", "export", "rollout",
                              "demo", "transform", "signal", "info"}) {
    EXPECT_TRUE(contains(r.out, command)) << command;
  }
  EXPECT_TRUE(contains(r.out, "--threads INT:NONNEGATIVE=0")) << "defaults are shown";
}

TEST(Cli, UnknownFlagIsAUsageError) {
  const auto r = run_craft("inspect --frobnicate x");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "craft inspect: error:")) << r.err;
}

TEST(Cli, MissingSubcommandIsAUsageError) {
  const auto r = run_craft("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "craft: error:")) << r.err;
}

TEST(Cli, BadThreadsEnvironmentIsAUsageError) {
  const auto r =
      test::run_command("CRAFT_NUM_THREADS=zero " + std::string(CRAFT_CLI_PATH) + " info");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "CRAFT_NUM_THREADS")) << r.err;
}

TEST(Cli, InfoReportsBlasAndThreads) {
  const auto r = run_craft("--threads 1 info");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json info = Json::parse(r.out);
  EXPECT_EQ(info["intra_op_threads"], 1);
  EXPECT_FALSE(info["blas"]["name"].get<std::string>().empty());
  EXPECT_EQ(contains(r.err, "reference BLAS"), info["blas"]["reference"].get<bool>());
}

TEST(CliInspect, SummarisesAValidDataset) {
  TempDir dir;
  datasets::write_episode(dir.file("episode_0.hdf5"), test::make_episode(50, 1000.0));
  Episode failure = test::make_episode(100, 1000.0);
  failure.torque_condition = "insufficient";
  datasets::write_episode(dir.file("episode_1.hdf5"), failure);
  const auto r = run_craft("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "2 episode files, 2 valid, 0 invalid")) << r.out;
  EXPECT_TRUE(contains(r.out, "1000 Hz")) << r.out;
  EXPECT_TRUE(contains(r.out, "global 8x10")) << r.out;
  EXPECT_TRUE(contains(r.out, "insufficient (1)")) << r.out;

  const auto j = run_craft("inspect --json " + dir.path());
  ASSERT_EQ(j.exit_code, 0);
  const Json report = Json::parse(j.out);
  EXPECT_EQ(report["num_valid"], 2);
  EXPECT_EQ(report["total_steps"], 150);
  EXPECT_DOUBLE_EQ(report["total_duration_s"].get<double>(), 3.0);
  const auto& labels = report["label_counts"];
  EXPECT_EQ(
      labels["no-contact"].get<int>() + labels["success"].get<int>() + labels["failure"].get<int>(),
      150);
  EXPECT_EQ(report["episodes"][0]["tactile_shape"], Json::parse("[1000, 2, 5]"));
}

TEST(CliInspect, GroupsRatesWithinFivePercent) {
  // Files that each carry their own mean rate read as one group, not one rate per file.
  TempDir dir;
  int i = 0;
  for (const double rate : {2000.0, 2050.0, 2000.0, 400.0, 10000.0}) {
    datasets::write_episode(dir.file("episode_" + std::to_string(i++) + ".hdf5"),
                            test::make_episode(10, rate, false));
  }
  const auto r = run_craft("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "tactile    400 Hz (1), 2000-2050 Hz (3), 10000 Hz (1);")) << r.out;
  EXPECT_TRUE(contains(r.out, "control    50 Hz (5)")) << r.out;
}

TEST(CliInspect, ReportsTheSkinAndRefusesMixedGeometries) {
  TempDir dir;
  datasets::write_episode(dir.file("episode_0.hdf5"), test::make_episode(10, 1000.0));
  auto r = run_craft("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "geometry   2 sensors (sensor_0, sensor_1) x 5 taxels, 1 axis (1)"))
      << r.out;
  Episode anyskin = test::make_episode(10, 1000.0);
  anyskin.tactile = NdArray<float>({200, 1, 5, 3}, 1.0f);
  anyskin.tactile_names = {"pad"};
  datasets::write_episode(dir.file("episode_1.hdf5"), anyskin);
  r = run_craft("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.out, "1 sensor (pad) x 5 taxels, 3 axes (1): episode_1.hdf5")) << r.out;
  EXPECT_TRUE(contains(r.out, "MIXED")) << r.out;
  EXPECT_TRUE(contains(r.err, "craft inspect: error: " + dir.path() +
                                  ": expected one tactile geometry in the dataset, found 2"))
      << r.err;
  EXPECT_TRUE(contains(r.err, "1 axis, taxels within x [-5, 5], y [-5, 5] mm: episode_0.hdf5"))
      << r.err;
  const Json report = Json::parse(run_craft("inspect --json " + dir.path()).out);
  ASSERT_EQ(report["tactile_geometries"].size(), 2u);
  EXPECT_EQ(report["tactile_geometries"][1]["axes"], 3);
  EXPECT_EQ(report["episodes"][1]["tactile_geometry"]["names"], Json::parse("[\"pad\"]"));
}

TEST(CliInspect, RefusesABadFileNamingTheDataset) {
  TempDir dir;
  datasets::write_episode(dir.file("episode_0.hdf5"), test::make_episode(10, 1000.0));
  std::ofstream(dir.file("episode_1.hdf5")) << "not hdf5";
  const auto r = run_craft("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.out, "1 valid, 1 invalid")) << r.out;
  EXPECT_TRUE(contains(r.err, "craft inspect: error: " + dir.file("episode_1.hdf5") +
                                  ": file: expected an HDF5 file"))
      << r.err;
  const auto j = run_craft("inspect --json " + dir.file("episode_1.hdf5"));
  EXPECT_EQ(j.exit_code, 1);
  EXPECT_EQ(Json::parse(j.out)["episodes"][0]["valid"], false);
}

// The CLI's defaults are the library's: --help prints what the options structs hold.
TEST(CliDefaults, ComeFromTheLibrarysOptions) {
  const rollout::ClosedLoopOptions loop;
  const auto rollout = run_craft("rollout --help");
  ASSERT_EQ(rollout.exit_code, 0) << rollout.err;
  EXPECT_TRUE(contains(rollout.out, "--rollouts INT:POSITIVE=" + std::to_string(loop.rollouts)))
      << rollout.out;
  EXPECT_TRUE(contains(rollout.out, "--workers INT:POSITIVE=" + std::to_string(loop.workers)))
      << rollout.out;
  EXPECT_TRUE(contains(rollout.out, "--torque TEXT:{sufficient,insufficient}=sufficient"))
      << rollout.out;
  const sim::GenerateOptions generate;
  const auto help = run_craft("generate --help");
  ASSERT_EQ(help.exit_code, 0) << help.err;
  EXPECT_TRUE(contains(help.out, "--workers INT:POSITIVE=" + std::to_string(generate.workers)))
      << help.out;
  EXPECT_TRUE(contains(help.out, "=" + generate.torque)) << help.out;
}

// The library names its options' fields; the CLI reports them as the flags the user typed.
TEST(CliErrors, NameTheFlagOfALibraryOption) {
  test::TempDir dir;
  auto r = run_craft("demo --episodes 4 --out " + dir.file("demo"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "craft demo: error: --episodes: expected >= 10")) << r.err;
  r = run_craft("generate --episodes 0 --out " + dir.file("data"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "craft generate: error: --episodes: expected a count >= 1")) << r.err;
  r = run_craft("rollout --bundle " + dir.file("none") + " --max-duration 0 --out " +
                dir.file("r"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "craft rollout: error: --max-duration: expected seconds > 0"))
      << r.err;
  // The library's "overrides" is --set, with the entry at fault.
  std::ofstream(dir.file("c.json")) << "{}";
  r = run_craft("info --config " + dir.file("c.json") + " --set train.steps");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "craft info: error: --set train.steps: expected key.path=value"))
      << r.err;
}

TEST(CliInspect, MissingPathFails) {
  const auto r = run_craft("inspect /no/such/dataset");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "craft inspect: error: /no/such/dataset: no such file")) << r.err;
}

TEST(CliInfo, RefusesAConfigWithoutAModel) {
  TempDir dir;
  std::ofstream(dir.file("c.json")) << R"({"kind": "sweep"})";
  const auto r = run_craft("info --config " + dir.file("c.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("kind: expected \"estimator\" or \"policy\""), std::string::npos) << r.err;
  std::ofstream(dir.file("estimator.json")) << R"({"kind": "estimator"})";
  const auto typo =
      run_craft("info --config " + dir.file("estimator.json") + " --set model.chanels=[1]");
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_NE(typo.err.find("did you mean 'channels'"), std::string::npos) << typo.err;
}

}  // namespace
}  // namespace craft
