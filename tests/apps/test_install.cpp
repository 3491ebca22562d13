// `cmake --install` into a fresh prefix: the installed craft finds its assets and configs in
// <prefix>/share/craft, not in the source tree, and runs the demo from there.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/config.h"
#include "test_util.h"

namespace craft {
namespace {

TEST(Install, TheInstalledCraftRunsTheDemoFromItsPrefix) {
  test::TempDir dir;
  const std::string prefix = dir.file("prefix");
  const auto installed = test::run_command(std::string(CRAFT_CMAKE_COMMAND) + " --install " +
                                           CRAFT_BUILD_DIR + " --prefix " + prefix);
  ASSERT_EQ(installed.exit_code, 0) << installed.out << installed.err;
  for (const char* file : {"bin/craft", "bin/craft_runtime_replay", "include/craft/runtime.h",
                           "share/craft/assets/unscrew.xml", "share/craft/configs/act_cpu.json"}) {
    EXPECT_TRUE(std::filesystem::exists(prefix + "/" + file)) << file;
  }
  // Run from another folder, with no data folder named: the prefix is where the data is found.
  const std::string craft =
      "cd " + dir.path() + " && env -u CRAFT_DATA_DIR " + prefix + "/bin/craft";
  const auto info = test::run_command(craft + " info");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(Json::parse(info.out)["data_dir"], prefix + "/share/craft") << info.out;
  const auto demo =
      test::run_command(craft + " -q demo --out " + dir.file("demo") +
                        " --episodes 10 --epochs 1 --windows-per-class 16 --rollouts 1");
  ASSERT_EQ(demo.exit_code, 0) << demo.out << demo.err;
  EXPECT_NE(demo.out.find("Table 1"), std::string::npos) << demo.out;
  EXPECT_TRUE(std::filesystem::exists(dir.file("demo") + "/bundle/manifest.json"));
}

}  // namespace
}  // namespace craft
