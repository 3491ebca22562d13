// Checkpoints under real faults (issue 29, item 5): a truncated or corrupted file is refused by
// eval, export, --resume and --init, naming it; a save killed with SIGKILL or meeting a full
// disk leaves the checkpoint saved before it loadable. Real training runs through the CLI.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "core/fs.h"
#include "estimator_fixtures.h"
#include "models/checkpoint.h"
#include "test_util.h"

namespace craft {
namespace {

namespace fs = std::filesystem;

void truncate_to_half(const std::string& path) {
  fs::resize_file(path, fs::file_size(path) / 2);
}

// 256 bytes: wider than the zip's alignment padding, so the flip lands in an entry's bytes.
void flip_middle_bytes(const std::string& path) {
  std::string bytes = read_file(path);
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 256 && i < bytes.size(); ++i) {
    bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

/// The step recorded in a checkpoint that opens (every entry checked against its CRC-32).
int64_t saved_step(const std::string& path) {
  auto archive = models::open_checkpoint(path, torch::kCPU);
  c10::IValue meta;
  archive.read("meta", meta);
  return Json::parse(meta.toStringRef()).at("step").get<int64_t>();
}

std::vector<std::string> temp_files(const std::string& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".last.pt.tmp.", 0) == 0) found.push_back(name);
  }
  return found;
}

class CheckpointFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::TempDir("checkpoint-faults");
    root_ = scratch_->path();
    test::write_synthetic_dataset(root_ + "/data", 4);
    write_file_atomic(root_ + "/cnn.json", test::tiny_estimator_config("cwt_cnn"));
    const auto train = test::run_craft("-q train --config " + root_ + "/cnn.json --data " + root_ +
                                       "/data --out " + root_ + "/run --set train.epochs=2");
    ASSERT_EQ(train.exit_code, 0) << train.err;
  }
  static void TearDownTestSuite() {
    delete scratch_;
    scratch_ = nullptr;
  }
  /// A copy of the trained run, to damage.
  static std::string copy_run(const std::string& name) {
    const std::string dir = root_ + "/" + name;
    fs::copy(root_ + "/run", dir, fs::copy_options::recursive);
    return dir;
  }
  /// `craft args` exits 1, naming `file` as a damaged checkpoint.
  static void expect_refused(const std::string& args, const std::string& file) {
    SCOPED_TRACE(args);
    const auto r = test::run_craft("-q " + args);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(file + ": expected a CRAFT checkpoint, found a corrupted file"),
              std::string::npos)
        << r.err;
  }
  static test::TempDir* scratch_;
  static std::string root_;
};
test::TempDir* CheckpointFaults::scratch_ = nullptr;
std::string CheckpointFaults::root_;

TEST_F(CheckpointFaults, DamagedFilesAreRefusedByEvalExportAndResume) {
  const struct {
    const char* name;
    void (*damage)(const std::string&);
  } damages[] = {{"truncated", truncate_to_half}, {"flipped", flip_middle_bytes}};
  for (const auto& d : damages) {
    SCOPED_TRACE(d.name);
    const std::string run = copy_run(std::string("run-") + d.name);
    d.damage(run + "/best.pt");
    expect_refused("eval --run " + run, run + "/best.pt");
    expect_refused("export --estimator " + run + " --out " + run + "/bundle", run + "/best.pt");
    EXPECT_FALSE(path_exists(run + "/bundle"));
    d.damage(run + "/last.pt");
    expect_refused("train --out " + run + " --resume --set train.epochs=3", run + "/last.pt");
  }
  // The same check in the library, for a file that is no zip at all.
  write_file_atomic(root_ + "/text.pt", "not a checkpoint\n");
  test::expect_error([&] { models::open_checkpoint(root_ + "/text.pt", torch::kCPU); },
                     {root_ + "/text.pt: expected a CRAFT checkpoint, found a corrupted file",
                      "Not a zip archive"});
}

// --init reads another run's checkpoint through the same check.
TEST_F(CheckpointFaults, DamagedInitCheckpointIsRefused) {
  const std::string run = copy_run("run-init");
  flip_middle_bytes(run + "/last.pt");
  const std::string policy = root_ + "/policy.json";
  write_file_atomic(policy, R"({"kind": "policy", "model": {"type": "act", "cameras": ["top"]}})");
  const auto r = test::run_craft("-q train --config " + policy + " --data " + root_ +
                                 "/data --out " + root_ + "/policy-run --init " + run);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(run + "/last.pt: expected a CRAFT checkpoint, found a corrupted file"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(path_exists(root_ + "/policy-run/last.pt"));
}

/// Starts `craft train` saving last.pt at every step, and SIGKILLs it while a save is under
/// way (its temporary file has just appeared). Returns whether the kill met a save.
bool kill_during_save(const std::string& run, const std::string& args) {
  const int watch_fd = inotify_init1(IN_CLOEXEC);
  EXPECT_GE(watch_fd, 0);
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string command = std::string(CRAFT_CLI_PATH) + " -q " + args + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill at the third save's temporary; give up after a minute (the child failed early). The
  // run folder appears (moved into place) just before the first step: watch it from then on.
  int seen = 0;
  alignas(inotify_event) char buffer[4096];
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  while (!path_exists(run) && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  inotify_add_watch(watch_fd, run.c_str(), IN_CREATE);
  while (seen < 3 && std::chrono::steady_clock::now() < give_up) {
    pollfd ready{watch_fd, POLLIN, 0};
    if (poll(&ready, 1, 1000) <= 0) continue;
    const ssize_t n = read(watch_fd, buffer, sizeof buffer);
    for (ssize_t i = 0; i < n;) {
      const auto* event = reinterpret_cast<const inotify_event*>(buffer + i);
      if (event->len > 0 && std::string(event->name).rfind(".last.pt.tmp.", 0) == 0) ++seen;
      i += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
    }
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  close(watch_fd);
  return WIFSIGNALED(status) && !temp_files(run).empty();
}

TEST_F(CheckpointFaults, KilledSaveLeavesTheLastCheckpointLoadable) {
  const std::string train = "train --config " + root_ + "/cnn.json --data " + root_ + "/data";
  const std::string saves = " --set train.epochs=0 train.steps=2000 train.save_every=1";
  std::string interrupted;  ///< a run whose kill met a save
  int64_t interrupted_step = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::string run = root_ + "/killed-" + std::to_string(attempt);
    const bool met_a_save = kill_during_save(run, train + " --out " + run + saves);
    int64_t step = 0;
    ASSERT_NO_THROW(step = saved_step(run + "/last.pt")) << run;
    EXPECT_GE(step, 2);
    if (met_a_save && interrupted.empty()) {
      interrupted = run;
      interrupted_step = step;
    }
  }
  ASSERT_FALSE(interrupted.empty()) << "no kill landed while a checkpoint was being written";
  // The resume finishes the run from the intact checkpoint and clears the dead temporary.
  const auto resumed = test::run_craft("-q train --out " + interrupted + " --resume --set " +
                                       "train.steps=" + std::to_string(interrupted_step + 5));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_TRUE(temp_files(interrupted).empty());
  EXPECT_EQ(saved_step(interrupted + "/last.pt"), interrupted_step + 5);
}

/// A tmpfs of `size_kib` mounted on `dir` for the test's lifetime.
class SmallDisk {
 public:
  SmallDisk(const std::string& dir, int64_t size_kib) : dir_(dir) {
    make_dirs(dir);
    const std::string options = "size=" + std::to_string(size_kib) + "k";
    mounted_ = mount("craft-test", dir.c_str(), "tmpfs", 0, options.c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted_) umount(dir_.c_str());
  }
  bool mounted() const { return mounted_; }

 private:
  std::string dir_;
  bool mounted_ = false;
};

TEST_F(CheckpointFaults, FullDiskLeavesTheLastCheckpointLoadable) {
  if (geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root (CI runs as root)";
  // Room for the run and not for a second copy of last.pt: the next save fails.
  const std::string source = root_ + "/run";
  int64_t run_kib = 0;
  for (const auto& entry : fs::directory_iterator(source)) {
    run_kib += static_cast<int64_t>(fs::file_size(entry.path()) / 1024 + 8);
  }
  const int64_t checkpoint_kib = static_cast<int64_t>(fs::file_size(source + "/last.pt") / 1024);
  const std::string disk_dir = root_ + "/small-disk";
  SmallDisk disk(disk_dir, run_kib + checkpoint_kib / 2);
  ASSERT_TRUE(disk.mounted()) << "mount -t tmpfs failed: " << std::strerror(errno);
  const std::string run = disk_dir + "/run";
  fs::copy(source, run, fs::copy_options::recursive);
  const int64_t step_before = saved_step(run + "/last.pt");

  const auto r = test::run_craft("-q train --out " + run + " --resume --set train.epochs=4");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // The save names its checkpoint (last.pt or best.pt, whichever came first) and the cause.
  EXPECT_NE(r.err.find(run + "/"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(".pt: write failed: No space left on device"), std::string::npos) << r.err;
  EXPECT_TRUE(temp_files(run).empty()) << "a failed save leaves no temporary behind";
  int64_t step_after = -1;
  ASSERT_NO_THROW(step_after = saved_step(run + "/last.pt"));
  EXPECT_EQ(step_after, step_before);
}

}  // namespace
}  // namespace craft
