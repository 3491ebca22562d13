// `cmake --install` into a fresh prefix: the installed craft finds its assets and configs in
// <prefix>/share/craft, not in the source tree, and runs the demo from there; a robot's own
// program links the installed runtime with CMake or pkg-config and steps the demo's bundle.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/config.h"
#include "core/fs.h"
#include "test_util.h"

namespace craft {
namespace {

void install(const std::string& prefix) {
  const auto installed = test::run_command(std::string(CRAFT_CMAKE_COMMAND) + " --install " +
                                           CRAFT_BUILD_DIR + " --prefix " + prefix);
  ASSERT_EQ(installed.exit_code, 0) << installed.out << installed.err;
}

#ifdef CRAFT_INSTALLS_RUNTIME_LIBRARY
/// examples/cpp/record_loop (built with robot_loop) records 1 s from its threads into an episode
/// that the installed craft reads; built with pkg-config's flags alone, it records too.
void recorder_program_links_the_installed_recorder(const std::string& prefix,
                                                   const test::TempDir& dir) {
  const auto recorded = test::run_command(dir.file("robot") + "/record_loop " +
                                          dir.file("rec.hdf5") + " --seconds 1");
  ASSERT_EQ(recorded.exit_code, 0) << recorded.out << recorded.err;
  EXPECT_NE(recorded.out.find("steps (1.0 s), tactile"), std::string::npos) << recorded.out;
  const auto inspected = test::run_command(prefix + "/bin/craft inspect " + dir.file("rec.hdf5"));
  ASSERT_EQ(inspected.exit_code, 0) << inspected.out << inspected.err;
  EXPECT_NE(inspected.out.find("outcome    success (1)"), std::string::npos) << inspected.out;
  const std::string pc = "PKG_CONFIG_PATH=" + prefix + "/lib/pkgconfig pkg-config";
  const auto compiled = test::run_command(
      "c++ " + std::string(CRAFT_SOURCE_DIR) + "/examples/cpp/record_loop.cpp $(" + pc +
      " --cflags --libs craft-recorder) -o " + dir.file("record_pc"));
  ASSERT_EQ(compiled.exit_code, 0) << compiled.err;
  const auto ran =
      test::run_command(dir.file("record_pc") + " " + dir.file("rec2.hdf5") + " --seconds 0.2");
  EXPECT_EQ(ran.exit_code, 0) << ran.err;
  // The library's exports are the header's API alone.
  const auto symbols = test::run_command("nm -D --defined-only -C " + prefix +
                                         "/lib/libcraft_recorder.so | grep -c ' T '");
  EXPECT_EQ(symbols.out, "9\n") << symbols.out;
}

/// A robot's own program (examples/cpp) configured with find_package(craft) against `prefix`,
/// and compiled with pkg-config's flags alone, each stepping `bundle` for 1.5 s.
void robot_program_links_the_installed_runtime(const std::string& prefix, const test::TempDir& dir,
                                               const std::string& bundle) {
  for (const char* file : {"lib/libcraft_runtime.so", "lib/libcraft_recorder.so",
                           "lib/cmake/craft/craftConfig.cmake", "lib/pkgconfig/craft-runtime.pc",
                           "lib/pkgconfig/craft-recorder.pc", "include/craft/recorder.h"}) {
    EXPECT_TRUE(std::filesystem::exists(prefix + "/" + file)) << file;
  }
  const std::string example = std::string(CRAFT_SOURCE_DIR) + "/examples/cpp";
  const std::string cmake = CRAFT_CMAKE_COMMAND;
  const auto built = test::run_command(
      cmake + " -S " + example + " -B " + dir.file("robot") + " -DCMAKE_PREFIX_PATH=" + prefix +
      " > " + dir.file("robot.log") + " && " + cmake + " --build " + dir.file("robot"));
  ASSERT_EQ(built.exit_code, 0) << built.out << built.err << read_file(dir.file("robot.log"));
  const auto stepped =
      test::run_command(dir.file("robot") + "/robot_loop " + bundle + " --seconds 1.5");
  ASSERT_EQ(stepped.exit_code, 0) << stepped.out << stepped.err;
  EXPECT_NE(stepped.out.find("16 joints, 16 actions, 0 cameras, policy external, recovery "
                             "trajectory, safety clamp"),
            std::string::npos)
      << stepped.out;
  EXPECT_NE(stepped.out.find("75 steps at 50 Hz"), std::string::npos) << stepped.out;
  const std::string pc = "PKG_CONFIG_PATH=" + prefix + "/lib/pkgconfig pkg-config";
  const auto compiled =
      test::run_command("c++ " + example + "/robot_loop.cpp $(" + pc +
                        " --cflags --libs craft-runtime) -o " + dir.file("robot_pc"));
  ASSERT_EQ(compiled.exit_code, 0) << compiled.err;
  const auto ran = test::run_command(dir.file("robot_pc") + " " + bundle + " --seconds 0.2");
  EXPECT_EQ(ran.exit_code, 0) << ran.err;
  // The library's exports are the header's API alone.
  const auto symbols = test::run_command("nm -D --defined-only -C " + prefix +
                                         "/lib/libcraft_runtime.so | grep -c ' T '");
  EXPECT_EQ(symbols.out, "10\n") << symbols.out;
  recorder_program_links_the_installed_recorder(prefix, dir);
}
#endif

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
#ifdef CRAFT_INSTALLS_RUNTIME_LIBRARY
  robot_program_links_the_installed_runtime(prefix, dir, dir.file("demo") + "/bundle");
#endif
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
