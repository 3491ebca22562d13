#pragma once
// Shared test helpers: temporary folders, running the built `craft` binary, and small valid
// episodes to start fixtures from.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "datasets/episode.h"

#if defined(__SANITIZE_ADDRESS__)  // gcc
#define CRAFT_TEST_ASAN 1
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer)
#define CRAFT_TEST_ASAN 1
#endif
#endif

namespace craft::test {

/// Whether this build runs under AddressSanitizer (scripts/sanitize.sh), which replaces malloc.
#ifdef CRAFT_TEST_ASAN
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif

/// A fresh folder under $TMPDIR (default /tmp), named craft-<tag>-XXXXXX and removed with its
/// contents on destruction. Every test scratch folder is one, so a run leaves nothing behind:
/// a policy test writes over a gigabyte of checkpoints.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs `command` through /bin/sh, capturing stdout and stderr separately.
CommandResult run_command(const std::string& command);

/// Runs the built craft binary with `args` (already shell-quoted where needed).
CommandResult run_craft(const std::string& args);

/// --set for an estimator trained on make_episode()'s short episodes, whose first two thirds
/// (no-contact, success) end inside a paper-sized input history: only failure is left to learn.
inline constexpr const char* kOnlyFailureAfterTheHistory = " --set 'data.classes=[\"failure\"]'";

/// A valid craft-format episode of the simulator: T steps at 50 Hz, 16-dim qpos/action (the
/// paper's robot, unnamed in the file), tactile at
/// `tactile_rate_hz` (0 = none), one 8x10 camera "global" (when `with_images`), labels.
Episode make_episode(int64_t steps = 20, double tactile_rate_hz = 1000.0, bool with_images = true);

/// Makes `dir` and writes `count` make_episode(steps, 1000.0, with_images) episodes into it as
/// episode_<i>.hdf5, sufficient and insufficient torque in turn (sufficient first), each passed
/// to `edit` (when given) before it is written. Returns `dir`.
std::string write_episodes(const std::string& dir, int count, int64_t steps, bool with_images,
                           const std::function<void(Episode&)>& edit = {});

/// Writes an edited bundle manifest (or one whose files were edited) with every listed file's
/// checksum recomputed, as a consistent edit would.
void rewrite_manifest(const std::string& bundle_dir, Json manifest);

/// Whether /usr/bin/python3 can import every module in `modules` ("numpy scipy").
bool python_has(const std::string& modules);

/// "/usr/bin/python3 lacks X (Debian's python3-X; scripts/install_deps.sh installs it)".
std::string python_missing(const std::string& modules);

/// Every test that needs Debian's python3 starts with this: it is skipped, naming what to
/// install, unless /usr/bin/python3 imports every module of `modules` ("numpy scipy").
#define CRAFT_REQUIRE_PYTHON(modules)                       \
  if (!::craft::test::python_has(modules)) {                \
    GTEST_SKIP() << ::craft::test::python_missing(modules); \
  }

/// Runs `f`, expecting an Error whose message contains every fragment.
template <typename F>
void expect_error(F&& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << fragments.front() << "'";
  } catch (const Error& e) {
    for (const auto& fragment : fragments) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
          << "'" << e.what() << "' lacks '" << fragment << "'";
    }
  }
}

}  // namespace craft::test
