// The craft CLI when things go wrong: failed starts, stop signals at random moments (alone and
// under --nproc), tiny data sets, logs without a terminal, global flags after the command, and
// the rough edges a new user met first. Every case runs the real binary on real HDF5 files.

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "core/config.h"
#include "core/fs.h"
#include "core/text.h"
#include "estimator_fixtures.h"
#include "test_util.h"

extern char** environ;

namespace craft {
namespace {

using test::run_command;
using test::run_craft;
using test::TempDir;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// The last line of `text` that starts with `prefix`, "" when none does.
std::string last_line_starting(const std::string& text, const std::string& prefix) {
  std::string found;
  for (const std::string& line : split(text, '\n')) {
    if (line.rfind(prefix, 0) == 0) found = line;
  }
  return found;
}

/// What a folder holds, names sorted, hidden ones too.
std::vector<std::string> entries(const std::string& dir) {
  std::vector<std::string> names;
  if (!std::filesystem::exists(dir)) return names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// Four synthetic episodes (two per torque condition) and the tiny estimator config, shared.
class CliFailures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new TempDir("cli-failures");
    test::write_synthetic_dataset(data(), 2);
    write_file_atomic(config(), test::tiny_estimator_config("cwt_cnn"));
  }
  static void TearDownTestSuite() {
    delete scratch_;
    scratch_ = nullptr;
  }
  static std::string data() { return scratch_->file("data"); }
  static std::string config() { return scratch_->file("cwt_cnn.json"); }
  /// `craft train` of the tiny config into `out`, with `extra` flags.
  static test::CommandResult train(const std::string& out, const std::string& extra = "") {
    return run_craft("train --config " + config() + " --data " + data() + " --out " + out + " " +
                     extra);
  }
  static TempDir* scratch_;
};
TempDir* CliFailures::scratch_ = nullptr;

// Item 1: a start that fails leaves nothing; a run that never stepped starts again.
TEST_F(CliFailures, AFailedStartLeavesNothingBehind) {
  TempDir dir("failed-start");
  const std::string out = dir.file("runs/R");
  auto r =
      run_craft("train --config " + config() + " --data " + dir.file("missing") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(entries(dir.path()).empty()) << "left " << entries(dir.path()).size() << " entries";
  // The same command with good data then works: nothing is in the way.
  r = train(out, "--set train.epochs=1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(dir.file("runs")), std::vector<std::string>{"R"});
  // A run with a checkpoint is refused, saying how to continue it.
  r = train(out, "--set train.epochs=1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "found a run in " + out + " at step")) << r.err;
  EXPECT_TRUE(contains(r.err, "--resume continues it")) << r.err;
  // A run that never took a step (no last.pt) is started again without rm.
  std::filesystem::remove(out + "/last.pt");
  std::filesystem::remove(out + "/best.pt");
  r = train(out, "--set train.epochs=1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "holds a run with nothing to resume")) << r.err;
  EXPECT_TRUE(path_exists(out + "/last.pt"));
  // Files that are no run's are left alone and named as such.
  make_dirs(dir.file("mine"));
  write_file_atomic(dir.file("mine/notes.txt"), "keep");
  r = train(dir.file("mine"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "that are not a run's")) << r.err;
  EXPECT_EQ(entries(dir.file("mine")), std::vector<std::string>{"notes.txt"});
}

/// Checks a run folder after a stop signal, whenever it came: nothing at all (before the first
/// step), or an interrupted run with last.pt and the line saying how to resume it.
void expect_stopped_cleanly(const test::CommandResult& r, const std::string& parent,
                            const std::string& out, int signal, const std::string& when) {
  EXPECT_EQ(r.exit_code, 128 + signal) << when << "\n" << r.err;
  for (const std::string& name : entries(parent)) {
    EXPECT_EQ(name, "R") << when << ": a staging folder was left";
  }
  if (!path_exists(out)) {
    EXPECT_FALSE(contains(r.err, "last.pt is saved")) << when;
    return;
  }
  const Json run = load_json_file(out + "/run.json");
  EXPECT_EQ(run.value("status", ""), "interrupted") << when;
  EXPECT_EQ(run.value("interrupted_by", ""), signal == SIGINT ? "SIGINT" : "SIGTERM") << when;
  EXPECT_TRUE(path_exists(out + "/last.pt")) << when;
  for (const std::string& name : entries(out)) {
    EXPECT_FALSE(contains(name, ".tmp")) << when << ": a partial file " << name;
  }
  EXPECT_TRUE(contains(r.err, "interrupted by " + run.value("interrupted_by", "") + " at step " +
                                  std::to_string(run.value("steps", 0))))
      << when << "\n"
      << r.err;
  EXPECT_TRUE(contains(r.err, "craft train --out " + out + " --resume continues the run")) << when;
}

/// `craft train` stopped by `signal` after `delay_s` through timeout(1), which signals the
/// process and then its process group, as a scheduler's stop or a terminal's Ctrl-C does.
test::CommandResult train_stopped(const std::string& flags, int signal, double delay_s) {
  char command[1024];
  std::snprintf(command, sizeof command, "timeout --preserve-status -s %s %.2f %s train %s",
                signal == SIGINT ? "INT" : "TERM", delay_s, CRAFT_CLI_PATH, flags.c_str());
  return run_command(command);
}

/// Whether `dir` holds an entry whose name contains `part`.
bool holds_entry(const std::string& dir, const std::string& part) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (contains(e.path().filename().string(), part)) return true;
  }
  return false;
}

/// `craft train <flags>` sent `signal` the moment `ready()` holds (polled every millisecond):
/// a moment picked by what the run is doing, not by the clock. The result as run_command's.
test::CommandResult train_signalled_when(const std::string& flags, int signal,
                                         const std::function<bool()>& ready,
                                         const std::string& log) {
  const std::string command = "exec " + std::string(CRAFT_CLI_PATH) + " train " + flags + " >" +
                              log + ".out 2>" + log + ".err";
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  pid_t pid = 0;
  test::CommandResult r;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
    return r;
  }
  int status = 0;
  bool sent = false;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (!sent && ready()) {
      ::kill(pid, signal);
      sent = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_file(log + ".out");
  r.err = read_file(log + ".err");
  if (!sent) r.err += "\n(test: the run ended before the moment came)";
  return r;
}

// Item 2: SIGINT and SIGTERM while the run is staged, at the first step and during a checkpoint
// write end the run cleanly, and so do signals at random moments; --resume finishes the run.
TEST_F(CliFailures, StopSignalsAtAnyMomentLeaveNothingOrAResumableRun) {
  const std::string flags = "--config " + config() + " --data " + data() +
                            " --set train.epochs=200 --set train.save_every=1";
  using Ready = std::function<bool(const std::string& parent, const std::string& out)>;
  const std::vector<std::tuple<std::string, int, Ready>> moments = {
      {"while the run is staged", SIGINT,
       [](const std::string& parent, const std::string&) {
         return holds_entry(parent, ".R.tmp.");
       }},
      {"at the first step", SIGTERM,
       [](const std::string&, const std::string& out) { return path_exists(out); }},
      {"during a checkpoint write", SIGINT,
       [](const std::string&, const std::string& out) {
         return holds_entry(out, ".last.pt.tmp.");
       }},
  };
  std::string resumable;
  std::vector<std::unique_ptr<TempDir>> dirs;
  for (const auto& entry : moments) {
    // Named, not bound: a lambda may not capture a structured binding in C++17.
    const std::string& moment = std::get<0>(entry);
    const int signal = std::get<1>(entry);
    const Ready& ready = std::get<2>(entry);
    dirs.push_back(std::make_unique<TempDir>("stop"));
    const std::string parent = dirs.back()->path(), out = dirs.back()->file("R");
    const auto r = train_signalled_when(
        flags + " --out " + out, signal, [&] { return ready(parent, out); }, scratch_->file("log"));
    expect_stopped_cleanly(r, parent, out, signal, moment);
    if (moment == "while the run is staged") {
      EXPECT_FALSE(path_exists(out));
      EXPECT_TRUE(contains(r.err, "before the first step: nothing was kept")) << r.err;
    } else {
      EXPECT_TRUE(path_exists(out)) << moment;
      resumable = out;
    }
  }
  // At random moments (timeout signals the process, then its group: the same stop twice).
  std::mt19937 rng(48);
  std::uniform_real_distribution<double> delay_s(0.3, 3.0);
  for (int i = 0; i < 4; ++i) {
    dirs.push_back(std::make_unique<TempDir>("stop"));
    const std::string out = dirs.back()->file("R");
    const int signal = i % 2 == 0 ? SIGINT : SIGTERM;
    const double delay = delay_s(rng);
    const auto r = train_stopped(flags + " --out " + out, signal, delay);
    expect_stopped_cleanly(r, dirs.back()->path(), out, signal,
                           "after " + std::to_string(delay) + " s");
  }
  ASSERT_FALSE(resumable.empty());
  const auto resumed = run_craft("-q train --out " + resumable + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(load_json_file(resumable + "/run.json").value("status", ""), "finished");
}

// Item 2 under --nproc 2: every rank stops after the same step, rank 0 writes, resume finishes.
TEST_F(CliFailures, StopSignalsUnderNprocStopEveryRank) {
  const std::string flags = "--nproc 2 --dist-timeout 30 --config " + config() + " --data " +
                            data() + " --set train.epochs=200 --set train.save_every=1";
  std::string resumable;
  std::vector<std::unique_ptr<TempDir>> dirs;
  for (const double delay : {1.2, 3.5}) {
    dirs.push_back(std::make_unique<TempDir>("stop-nproc"));
    const std::string out = dirs.back()->file("R");
    const auto r = train_stopped(flags + " --out " + out, SIGTERM, delay);
    expect_stopped_cleanly(r, dirs.back()->path(), out, SIGTERM,
                           "--nproc 2 after " + std::to_string(delay));
    EXPECT_FALSE(contains(r.err, "killed by signal 6")) << r.err;
    if (path_exists(out)) resumable = out;
  }
  ASSERT_FALSE(resumable.empty()) << "no signal came during training";
  const auto resumed = run_craft("-q train --nproc 2 --out " + resumable + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_TRUE(contains(resumed.out, "(finished)")) << resumed.out;
  EXPECT_TRUE(contains(resumed.out, "world size 2")) << resumed.out;
}

// Item 3: four episodes train with the defaults' fraction; what cannot is said all at once.
TEST_F(CliFailures, TinyDataSetsTrainOrSayWhatToChange) {
  TempDir dir("tiny");
  auto r = train(dir.file("R"), "--set data.val_fraction=0.2 --set train.epochs=1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err,
                       "rounds to no validation episode of insufficient, sufficient; "
                       "holding out one episode of each"))
      << r.err;
  EXPECT_EQ(load_json_file(dir.file("R/split.json")).at("val").size(), 2u);

  // One episode at a rate the bands do not fit: both problems, in one error, and no folder.
  test::SyntheticEpisodeSpec spec;
  spec.tactile_rate_hz = 300.0;
  test::write_synthetic_dataset(dir.file("one"), 1, spec);
  std::filesystem::remove(dir.file("one/episode_001.hdf5"));
  r = run_craft("train --config " + config() + " --data " + dir.file("one") + " --out " +
                dir.file("R1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "2 problems with the data and the config")) << r.err;
  EXPECT_TRUE(contains(r.err, "1 of 1 episodes refuse")) << r.err;
  EXPECT_TRUE(contains(r.err, "training needs 2 episodes or more")) << r.err;
  EXPECT_FALSE(path_exists(dir.file("R1")));
}

// Item 4: without a terminal, progress ends on a line with the real count and "done in".
TEST_F(CliFailures, LogsWithoutATerminalEndOnADoneLine) {
  TempDir dir("logs");
  auto r = run_craft("generate --episodes 2 --out " + dir.file("data"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string last = last_line_starting(r.err, "generate:");
  EXPECT_TRUE(contains(last, "100% 2/2 episode") && contains(last, "done in")) << r.err;
  EXPECT_EQ(last_line_starting(r.err, "generate: 100%"), last) << "the end is drawn once";

  r = run_craft("rollout --rollouts 1 --out " + dir.file("rollouts"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  last = last_line_starting(r.err, "rollout:");
  EXPECT_TRUE(contains(last, "100% 1/1 rollout") && contains(last, "done in")) << r.err;
  EXPECT_TRUE(contains(r.out, "success rate 100.0%") || contains(r.out, "success rate 0.0%"))
      << "summaries print percentages: " << r.out;

  r = train(dir.file("R"), "--set train.epochs=2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  last = last_line_starting(r.err, "train:");
  const Json run = load_json_file(dir.file("R/run.json"));
  const std::string count = std::to_string(run.value("steps", 0)) + "/" +
                            std::to_string(run.value("total_steps", 0)) + " step";
  EXPECT_TRUE(contains(last, count) && contains(last, "done in")) << r.err;
  // Item 6: training prints one line on stdout, with its score as a percentage.
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_TRUE(contains(r.out, "best score ") && contains(r.out, "%")) << r.out;
}

// Item 5: the global flags go before or after the command.
TEST_F(CliFailures, GlobalFlagsAfterTheCommand) {
  TempDir dir("globals");
  auto r = train(dir.file("R"), "--set train.epochs=1 --threads 1 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(contains(r.err, "train:")) << "-q after the command is quiet: " << r.err;
  EXPECT_EQ(load_json_file(dir.file("R/run.json")).value("threads", 0), 1);
  r = run_craft("generate -q --episodes 1 --out " + dir.file("data"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(contains(r.err, "generate:")) << r.err;
  r = run_craft("info --threads 0x");
  EXPECT_EQ(r.exit_code, 2) << "a bad global flag after the command is still a usage error";
}

// Item 6: the rough edges.
TEST_F(CliFailures, RoughEdges) {
  // A required flag shows no default.
  auto r = run_craft("signal cwt --help");
  const std::string fs_line = last_line_starting(r.out, "  --fs");
  EXPECT_TRUE(contains(fs_line, "REQUIRED") && !contains(fs_line, "=")) << fs_line;
  // A config given to the wrong command says which one it is for.
  r = run_craft("train --config " + std::string(CRAFT_SOURCE_DIR) +
                "/configs/fig3/export_cact_sa_ra.json --data " + data() + " --out /nonexistent/R");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(r.err, "an export config: craft export --config")) << r.err;
  // The shipped configs are found from any folder.
  TempDir dir("edges");
  r = run_command("cd " + dir.path() + " && " + CRAFT_CLI_PATH +
                  " info --config configs/estimator_cwt_cnn.json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // Not implemented yet: the command's prefix, the words once, exit 2.
  r = train(dir.file("R"), "--set train.epochs=1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run_craft("export --estimator " + dir.file("R") + " --perception-only --out " +
                      dir.file("bundle"))
                .exit_code,
            0);
  Json manifest = load_json_file(dir.file("bundle/manifest.json"));
  manifest["backends"] = Json::array({"onnx"});
  test::rewrite_manifest(dir.file("bundle"), manifest);
  r = run_craft("rollout --bundle " + dir.file("bundle") + " --out " + dir.file("rollouts"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("craft rollout: error: ", 0), 0u) << r.err;
  EXPECT_TRUE(contains(r.err, "not implemented yet"));
  EXPECT_FALSE(contains(r.err, "not implemented yet: not implemented yet")) << r.err;
  // craft demo's default output folder is ignored by git.
  const auto git = run_command("git -C " + std::string(CRAFT_SOURCE_DIR) + " rev-parse");
  if (git.exit_code == 0) {
    EXPECT_EQ(run_command("git -C " + std::string(CRAFT_SOURCE_DIR) +
                          " check-ignore -q craft_demo/report.txt")
                  .exit_code,
              0);
  }
}

}  // namespace
}  // namespace craft
