// `craft demo` end to end at a tiny size: the real simulator, real training, a real bundle and
// real closed-loop rollouts.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/config.h"
#include "core/fs.h"
#include "test_util.h"

namespace craft {
namespace {

TEST(CliDemo, RunsThePipelineEndToEnd) {
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const auto r = test::run_craft("-q demo --out " + out +
                                 " --episodes 10 --epochs 1 --windows-per-class 16 --rollouts 1");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* heading : {"[1/6]", "[3/6]", "Table 1", "[5/6]", "[6/6]",
                              "Task success, scripted policy through the runtime", "Pictures:"}) {
    EXPECT_NE(r.out.find(heading), std::string::npos) << heading << "\n" << r.out;
  }
  const Json summary = load_json_file(out + "/demo.json");
  EXPECT_EQ(summary["dataset"]["episodes"], 10);
  for (const char* model : {"cwt_cnn", "seq_mlp"}) {
    const Json& e = summary["estimators"][model];
    EXPECT_EQ(e["confusion"].size(), 3u) << model;
    EXPECT_GT(e["num_params"].get<int64_t>(), 0) << model;
  }
  for (const char* cell : {"sufficient_recovery", "insufficient_recovery", "sufficient_no_recovery",
                           "insufficient_no_recovery"}) {
    EXPECT_TRUE(summary["rollouts"][cell].contains("success_rate")) << cell;
    // The safety limits come from the demonstrations, and the scripted loop stays inside them:
    // the simulator's numbers do not move with the limits on.
    const Json rollouts = load_json_file(out + "/rollouts/" + cell + "/summary.json");
    EXPECT_EQ(rollouts["safety_limited_steps"], 0) << cell;
    EXPECT_EQ(rollouts["unsafe_plan_steps"], 0) << cell;
  }
  const Json manifest = load_json_file(out + "/bundle/manifest.json");
  EXPECT_EQ(manifest["safety"]["source"], "data");
  EXPECT_EQ(manifest["recovery"]["type"], "trajectory") << "the data folder's recovery.json";
  // Without recovery the insufficient torque cannot loosen the screw, whatever the estimator.
  EXPECT_EQ(summary["rollouts"]["insufficient_no_recovery"]["success_rate"].get<double>(), 0.0);
  EXPECT_TRUE(std::filesystem::exists(out + "/bundle/manifest.json"));
  ASSERT_FALSE(summary["pictures"].empty());
  for (const auto& picture : summary["pictures"]) {
    EXPECT_GT(std::filesystem::file_size(picture.get<std::string>()), 1000u) << picture;
  }
}

TEST(CliDemo, RefusesANonEmptyFolder) {
  test::TempDir dir;
  write_file_atomic(dir.file("x"), "x");
  const auto r = test::run_craft("demo --out " + dir.path());
  EXPECT_EQ(r.exit_code, 1);
  // The library names its option; the CLI spells it as the flag.
  EXPECT_NE(r.err.find("craft demo: error: --out: expected a new or empty folder for the demo, "
                       "found files in " +
                       dir.path()),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace craft
