// `cmake --install` into a fresh prefix: the installed craft finds its assets and configs in
// <prefix>/share/craft, not in the source tree, and runs the demo from there.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/config.h"
#include "test_util.h"

namespace craft {
namespace {

void install(const std::string& prefix) {
  const auto installed = test::run_command(std::string(CRAFT_CMAKE_COMMAND) + " --install " +
                                           CRAFT_BUILD_DIR + " --prefix " + prefix);
  ASSERT_EQ(installed.exit_code, 0) << installed.out << installed.err;
}

TEST(Install, TheInstalledCraftRunsTheDemoFromItsPrefix) {
  test::TempDir dir;
  const std::string prefix = dir.file("prefix");
  ASSERT_NO_FATAL_FAILURE(install(prefix));
  for (const char* file :
       {"bin/craft", "bin/craft_runtime_replay", "include/craft/runtime.h",
        "share/craft/assets/unscrew.xml", "share/craft/configs/act_cpu.json",
        "share/craft/python/craft/onnx_export.py", "share/craft/python/craft/torch_nets.py"}) {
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

#ifdef CRAFT_PYTHON_INSTALL_DIR
// The Python package lands in the prefix's dist-packages, which /usr/bin/python3 searches for
// the default prefix /usr/local, and imports from there with the extension beside it.
TEST(Install, ThePythonPackageImportsFromItsPrefix) {
  test::TempDir dir;
  const std::string prefix = dir.file("prefix");
  ASSERT_NO_FATAL_FAILURE(install(prefix));
  const std::string site = prefix + "/" + CRAFT_PYTHON_INSTALL_DIR;
  for (const char* file : {"__init__.py", "__init__.pyi", "signals.py", "py.typed"}) {
    EXPECT_TRUE(std::filesystem::exists(site + "/craft/" + file)) << file;
  }
  const auto imported = test::run_command(
      "cd " + dir.path() + " && PYTHONPATH=" + site + " " + CRAFT_TEST_PYTHON +
      " -c 'import craft; print(craft.__file__); print(craft.signals.cwt([0.0] * 64, 1000.0, "
      "50.0, 150.0, 4).shape)'");
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  EXPECT_EQ(imported.out, site + "/craft/__init__.py\n(4, 64)\n");
  const auto path = test::run_command(std::string(CRAFT_TEST_PYTHON) +
                                      " -c 'import sys; print(\"\\n\".join(sys.path))'");
  EXPECT_NE(path.out.find("/usr/local/" + std::string(CRAFT_PYTHON_INSTALL_DIR) + "\n"),
            std::string::npos)
      << path.out;
}
#endif

}  // namespace
}  // namespace craft
