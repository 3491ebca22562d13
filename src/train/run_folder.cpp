#include "train/run_folder.h"

#include <dirent.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/fs.h"
#include "core/interrupt.h"
#include "distributed/group.h"

namespace craft::train {

namespace {

bool folder_is_empty(const std::string& dir) {
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) throw Error(dir + ": cannot open folder");
  bool empty = true;
  while (dirent* entry = readdir(d)) {
    const std::string name = entry->d_name;
    if (name != "." && name != "..") {
      empty = false;
      break;
    }
  }
  closedir(d);
  return empty;
}

void collect_differences(const Json& a, const Json& b, const std::string& prefix,
                         std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const std::string path = prefix.empty() ? it.key() : prefix + "." + it.key();
      if (!b.contains(it.key())) {
        out.push_back(path);
      } else {
        collect_differences(it.value(), b.at(it.key()), path, out);
      }
    }
    for (auto it = b.begin(); it != b.end(); ++it) {
      if (!a.contains(it.key())) out.push_back(prefix.empty() ? it.key() : prefix + "." + it.key());
    }
    return;
  }
  if (a != b) out.push_back(prefix.empty() ? "(root)" : prefix);
}

}  // namespace

RunStaging::~RunStaging() {
  std::error_code ec;
  if (committed) return;
  std::filesystem::remove_all(created_parent.empty() ? path : created_parent, ec);
}

namespace {

/// Removes the staging folders ".<name>.tmp.<pid>" in `parent` of processes that no longer run
/// (a second Ctrl-C, a kill -9): their runs never started.
void remove_dead_stagings(const std::filesystem::path& parent, const std::string& name) {
  const std::string prefix = "." + name + ".tmp.";
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(parent, ec)) {
    const std::string file = entry.path().filename().string();
    if (file.rfind(prefix, 0) != 0) continue;
    const std::string pid = file.substr(prefix.size());
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
      std::filesystem::remove_all(entry.path(), ec);
    }
  }
}

/// "runs/R" of "runs/R/": the folder's own name is the last part.
std::filesystem::path folder_path(const std::string& dir) {
  std::string trimmed = dir;
  while (trimmed.size() > 1 && trimmed.back() == '/') trimmed.pop_back();
  return trimmed;
}

/// The folder that holds `dir`.
std::filesystem::path parent_of(const std::string& dir) {
  const std::filesystem::path parent = folder_path(dir).parent_path();
  return parent.empty() ? "." : parent;
}

/// The outermost folder of `folder` that does not exist yet ("" when it does): what a failed
/// start removes again.
std::string first_missing_folder(std::filesystem::path folder) {
  std::string missing;
  while (!folder.empty() && folder != "." && !path_exists(folder.string())) {
    missing = folder.string();
    folder = folder.parent_path();
  }
  return missing;
}

/// ".<name>.tmp.<pid>" beside `dir`, fresh.
std::string staging_path_for(const std::string& dir) {
  const std::filesystem::path parent = parent_of(dir);
  const std::string name = folder_path(dir).filename().string();
  remove_dead_stagings(parent, name);
  const std::filesystem::path staging =
      parent / ("." + name + ".tmp." + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::remove_all(staging, ec);
  return staging.string();
}

}  // namespace

RunStart open_run(const std::string& out_dir, bool resume, distributed::DistributedGroup* group) {
  RunStart run;
  run.writer = group == nullptr || group->rank() == 0;
  run.run_dir = run.writer ? prepare_run_folder(out_dir, resume) : out_dir;
  run.dir = run.run_dir;
  if (run.writer && !resume) {
    run.staging = std::make_shared<RunStaging>(staging_path_for(run.run_dir));
    run.staging->created_parent = first_missing_folder(parent_of(run.run_dir));
    make_dirs(run.staging->path);
    run.dir = run.staging->path;
  }
  run.config_path = run_file(run.dir, kRunConfigFile);
  const std::string info = run_file(run.dir, kRunInfoFile);
  if (run.writer && resume) {
    if (path_exists(info)) run.previous_run = load_json_file(info);
    run.saved_config = load_json_file(run.config_path);
  }
  if (group != nullptr) {
    const Json sent = Json::parse(group->broadcast_bytes(
        Json{{"run", run.previous_run}, {"config", run.saved_config}}.dump(), "run folder"));
    run.previous_run = sent.at("run");
    run.saved_config = sent.at("config");
  }
  return run;
}

void commit_run(RunStart& start, distributed::DistributedGroup* group) {
  int signal = stop_signal();
  if (group != nullptr && group->world_size() > 1) {  // every rank stops, or none
    for (const std::string& other : group->all_gather_bytes(std::to_string(signal), "stop")) {
      if (signal == 0) signal = std::stoi(other);
    }
  }
  if (signal != 0) {
    throw InterruptedError(
        signal, "before the first step: nothing was kept (" + start.run_dir + " was not created)");
  }
  if (!start.staging || start.staging->committed) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(start.run_dir)) fs::remove_all(start.run_dir, ec);  // empty, or never stepped
  if (ec) throw Error(start.run_dir + ": cannot replace the folder: " + ec.message());
  make_dirs(parent_of(start.run_dir).string());
  fs::rename(start.staging->path, folder_path(start.run_dir), ec);
  if (ec) throw Error(start.run_dir + ": cannot move the run into place: " + ec.message());
  start.staging->committed = true;
  start.dir = start.run_dir;
  start.config_path = run_file(start.dir, kRunConfigFile);
}

void require_same_run(distributed::DistributedGroup* group, const Json& config,
                      const std::string& data_dir, const std::vector<std::string>& episodes) {
  if (group == nullptr) return;
  group->require_same("configs", config.dump());
  std::string listing;
  for (const std::string& name : episodes) {
    std::error_code error;
    const auto size = std::filesystem::file_size(std::filesystem::path(data_dir) / name, error);
    listing += name + ":" + (error ? "?" : std::to_string(size)) + "\n";
  }
  group->require_same("data (episode names and sizes)", listing);
}

Json to_json(const RunRecord& r) {
  Json j = write_fields(r);
  j["craft_version"] = CRAFT_VERSION;
  if (r.status == RunStatus::kRunning) return j;
  const TrainSummary& t = r.training;
  j["steps"] = t.steps;
  j["total_steps"] = t.total_steps;
  j["steps_per_epoch"] = t.steps_per_epoch;
  j["best_step"] = t.best_step;
  j["train_time_s"] = t.train_time_s;
  if (r.world_size > 1 && t.session_steps > 0) {
    j["allreduce_wait_ms_per_step"] =
        1e3 * t.allreduce_wait_s / static_cast<double>(t.session_steps);
  }
  j["last_validation"] = {{"loss", t.last_validation.loss}, {"metrics", t.last_validation.metrics}};
  if (r.status == RunStatus::kInterrupted) j["interrupted_by"] = signal_name(t.interrupted_by);
  return j;
}

void record_training(const TrainSummary& summary, RunRecord& record) {
  record.status = summary.finished         ? RunStatus::kFinished
                  : summary.interrupted_by ? RunStatus::kInterrupted
                                           : RunStatus::kStopped;
  record.training = summary;
}

std::string prepare_run_folder(const std::string& dir, bool resume) {
  if (dir.empty()) throw OptionError("out_dir", "expected a run folder, found an empty path");
  if (resume) {
    for (const char* needed : {kRunConfigFile, kRunLastCheckpoint}) {
      if (!path_exists(run_file(dir, needed))) {
        throw OptionFailure("resume", "expected an interrupted run folder with " +
                                          std::string(needed) + " in " + dir + ", found none");
      }
    }
    // A session killed during a save (kill -9, power loss) leaves its temporary beside the
    // checkpoint it was replacing; that checkpoint is intact, the temporary is garbage.
    remove_stale_temporaries(dir);
    return dir;
  }
  switch (run_folder_state(dir)) {
    case RunFolderState::kAbsent:
      return dir;
    case RunFolderState::kNeverStepped:
      std::fprintf(stderr,
                   "craft: %s holds a run with nothing to resume (no last.pt): starting it "
                   "again\n",
                   dir.c_str());
      return dir;
    case RunFolderState::kHasRun: {
      const std::string info = run_file(dir, kRunInfoFile);
      const Json run = path_exists(info) ? load_json_file(info) : Json::object();
      throw OptionFailure(
          "out_dir", "expected a new or empty run folder, found a run in " + dir + " at step " +
                         std::to_string(run.value("steps", int64_t{0})) + " (" +
                         run.value("status", std::string("status unknown")) +
                         "): --resume continues it; give another folder to start anew");
    }
    case RunFolderState::kOtherFiles:
      break;
  }
  throw OptionFailure("out_dir", "expected a new or empty run folder, found files in " + dir +
                                     " that are not a run's (no config.json)");
}

RunFolderState run_folder_state(const std::string& dir) {
  if (!path_exists(dir)) return RunFolderState::kAbsent;
  if (!is_directory(dir)) throw Error(dir + ": expected a run folder, found a file");
  if (folder_is_empty(dir)) return RunFolderState::kAbsent;
  if (path_exists(run_file(dir, kRunLastCheckpoint))) return RunFolderState::kHasRun;
  if (path_exists(run_file(dir, kRunConfigFile))) return RunFolderState::kNeverStepped;
  return RunFolderState::kOtherFiles;
}

std::vector<std::string> config_differences(const Json& a, const Json& b) {
  std::vector<std::string> out;
  collect_differences(a, b, "", out);
  std::sort(out.begin(), out.end());
  return out;
}

MetricsLog::MetricsLog(std::string path, int64_t keep_through_step) : path_(std::move(path)) {
  if (keep_through_step >= 0 && path_exists(path_)) {
    for (auto& record : read_metrics(path_)) {
      if (record.value("step", int64_t{0}) <= keep_through_step) records_.push_back(record);
    }
  }
  flush();
}

void MetricsLog::append(const Json& record) {
  CRAFT_DEMAND(record.contains("step") && record.contains("epoch") && record.contains("loss"),
               "a metrics record needs step, epoch and loss");
  records_.push_back(record);
  flush();
}

void MetricsLog::flush() const {
  std::string text;
  for (const auto& record : records_) text += record.dump() + "\n";
  write_file_atomic(path_, text);
}

std::vector<Json> read_metrics(const std::string& path) {
  std::istringstream lines(read_file(path));
  std::vector<Json> out;
  std::string line;
  int64_t number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (line.empty()) continue;
    try {
      out.push_back(Json::parse(line));
    } catch (const Json::exception& e) {
      throw Error(path + ": line " + std::to_string(number) + ": expected a JSON object, found '" +
                  line.substr(0, 60) + "'");
    }
  }
  return out;
}

void check_resume_changes(const Json& saved, const Json& requested, const std::string& source,
                          const std::string& config_path) {
  static const std::vector<std::string> kChangeable = {"train.steps", "train.epochs",
                                                       "train.log_every"};
  std::string refused;
  for (const auto& key : config_differences(saved, requested)) {
    const bool allowed =
        key.rfind("compute.", 0) == 0 ||
        std::find(kChangeable.begin(), kChangeable.end(), key) != kChangeable.end();
    if (!allowed) refused += (refused.empty() ? "" : ", ") + key;
  }
  if (!refused.empty()) {
    throw Error(source + ": expected the settings of " + config_path +
                " on resume (only train.steps, train.epochs, train.log_every and compute.* may "
                "change), found changes to " +
                refused);
  }
}

}  // namespace craft::train
