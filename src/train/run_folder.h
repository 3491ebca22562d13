#pragma once
// A training run's folder: config.json (the resolved config), run.json (seed, threads,
// device, versions, timing), split.json, metrics.jsonl, last.pt / best.pt checkpoints.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/run_record.h"

namespace craft::distributed {
class DistributedGroup;
}  // namespace craft::distributed

namespace craft::train {

using craft::to_json;  // the field-table to_json beside this namespace's own

/// What a run folder holds, for the error that refuses it and for a restart.
enum class RunFolderState {
  kAbsent,        ///< no such folder, or an empty one
  kNeverStepped,  ///< a run that never took a step (no last.pt): it may be started again
  kHasRun,        ///< a run with a checkpoint: resume it, or choose another folder
  kOtherFiles,    ///< files that are not a run's
};
RunFolderState run_folder_state(const std::string& dir);

/// Checks `dir` for a new run (absent, empty, or a run that never took a step: Error naming the
/// case otherwise, for a run saying how to resume it) or, with `resume`, for a resumed one
/// (config.json and last.pt there). Creates nothing. Returns the folder path.
std::string prepare_run_folder(const std::string& dir, bool resume);

/// The keys (dotted paths) whose values differ between two configs, sorted.
std::vector<std::string> config_differences(const Json& a, const Json& b);

/// A resumed run may change only train.steps, train.epochs, train.log_every and compute.*:
/// Error naming `source`, the run's `config_path` and every other key that differs between
/// the saved and the requested config.
void check_resume_changes(const Json& saved, const Json& requested, const std::string& source,
                          const std::string& config_path);

/// A new run's files until it commits: a hidden folder beside the run folder, removed unless
/// commit_run() renames it into place. So a run that fails before its first step leaves nothing.
struct RunStaging {
  std::string path;
  std::string created_parent;  ///< the folders made to hold it ("" = none), removed with it
  bool committed = false;
  explicit RunStaging(std::string staging_path) : path(std::move(staging_path)) {}
  RunStaging(const RunStaging&) = delete;
  RunStaging& operator=(const RunStaging&) = delete;
  ~RunStaging();
};

/// A run folder opened for a training session.
struct RunStart {
  std::string dir;                     ///< where the run's files are written now
  std::string run_dir;                 ///< the run folder (what run.json records, --out)
  std::string config_path;             ///< dir/config.json
  Json previous_run = Json::object();  ///< run.json of the session a resume continues
  Json saved_config;                   ///< a resume's config.json; null for a new run
  /// This process writes the folder: alone, or rank 0 of a data-parallel world.
  bool writer = true;
  /// A new run's staging folder (dir until commit_run); none for a resume or another rank.
  std::shared_ptr<RunStaging> staging;
};

/// prepare_run_folder(out_dir, resume), and for a resume the earlier session's run.json and
/// config.json. A new run writes into a staging folder (RunStart::staging) until commit_run.
/// In a data-parallel world rank 0 does that and sends what it read to the other ranks, which
/// never touch the folder (they may not see it).
RunStart open_run(const std::string& out_dir, bool resume,
                  distributed::DistributedGroup* group = nullptr);

/// Once every check before the first step has passed: a new run's staging folder becomes the
/// run folder (replacing a run there that never took a step), and `start` points at it.
/// InterruptedError when a stop signal came before (core/interrupt.h), to any rank of `group`:
/// nothing is kept.
void commit_run(RunStart& start, distributed::DistributedGroup* group = nullptr);

/// Data-parallel: refuses, on every rank, ranks started with another config or other data
/// (the episode names and file sizes of `episodes` in `data_dir`). Alone: nothing.
void require_same_run(distributed::DistributedGroup* group, const Json& config,
                      const std::string& data_dir, const std::vector<std::string>& episodes);

/// How a training session runs, for every kind of run.
struct TrainRunOptions {
  std::string data_dir;  ///< "" = the config's data.dir (policies), or the run's on resume
  std::string out_dir;
  bool resume = false;  ///< continue the interrupted run in out_dir from last.pt
  bool progress = true;
  /// The CLI's --threads (0 = not given: compute.threads applies when > 0).
  int cli_threads = 0;
  /// Stop after this step (last.pt saved); 0 = train to the end (train/trainer.h).
  int64_t stop_at_step = 0;
  /// The data-parallel world this process is a rank of; nullptr = alone.
  distributed::DistributedGroup* group = nullptr;
};

/// kStopped: at --stop-after; kInterrupted: by a stop signal (SIGINT, SIGTERM).
enum class RunStatus { kRunning, kFinished, kStopped, kInterrupted };
constexpr std::array<EnumName<RunStatus>, 4> enum_names(RunStatus) {
  return {{{RunStatus::kRunning, "running"},
           {RunStatus::kFinished, "finished"},
           {RunStatus::kStopped, "stopped"},
           {RunStatus::kInterrupted, "interrupted"}}};
}

/// One validation pass. `score` picks best.pt (higher is better).
struct Validation {
  double loss = 0.0;
  double score = 0.0;
  Json metrics = Json::object();  ///< logged with a "val_" prefix
};

/// How far a training session's optimisation got (train/trainer.h run_training).
struct TrainSummary {
  int64_t steps = 0;        ///< optimizer steps done in total
  int64_t total_steps = 0;  ///< steps the config asks for
  int64_t steps_per_epoch = 0;
  double best_score = 0.0;  ///< picks best.pt; higher is better
  int64_t best_step = 0;
  double train_time_s = 0.0;  ///< this session's wall time in the loop
  /// This session's time waiting for gradient all-reduces after backward (data-parallel).
  double allreduce_wait_s = 0.0;
  int64_t session_steps = 0;  ///< the steps this session made
  bool finished = false;      ///< reached total_steps
  int interrupted_by = 0;     ///< the stop signal that ended the session early; 0 = none
  Validation last_validation;
};

/// What run.json records of every kind of training run: the setup, the data, and how far the
/// optimisation got. The kinds add their own (train/estimator_run.h, train/policy_run.h).
struct RunRecord {
  std::string kind;  ///< "estimator", "policy"
  std::string run_dir;
  std::string model;  ///< "cwt_cnn", "seq_mlp", "act"
  uint64_t seed = 0;  ///< train.seed
  int threads = 0;
  std::string device;
  RunDataRecord data;  ///< the data: its folder, tactile rate, robot (and an estimator's input)
  std::string torch_version;
  int64_t num_params = 0;
  int64_t num_train = 0;  ///< samples
  int64_t num_val = 0;
  int64_t train_episodes = 0;
  int64_t val_episodes = 0;
  double dataset_time_s = 0.0;
  int world_size = 1;            ///< data-parallel ranks
  std::string backend = "none";  ///< "gloo", "nccl"; "none" alone
  int64_t batch_per_rank = 0;    ///< train.batch_size, capped by a rank's epoch share
  int64_t effective_batch = 0;   ///< batch_per_rank x world_size
  RunStatus status = RunStatus::kRunning;
  TrainSummary training;  ///< set when the session ends (record_training)
  /// The setup and the data, as run.json names them; to_json adds the optimisation's progress
  /// once the run is past kRunning.
  template <class V>
  void fields(V& v) {
    v("kind", kind);
    v("model", model);
    v("seed", seed);
    v("threads", threads);
    v("device", device);
    data.fields(v);
    v("torch_version", torch_version);
    v("num_params", num_params);
    v("num_train", num_train);
    v("num_val", num_val);
    v("train_episodes", train_episodes);
    v("val_episodes", val_episodes);
    v("dataset_time_s", dataset_time_s);
    v("world_size", world_size);
    v("backend", backend);
    v("batch_per_rank", batch_per_rank);
    v("effective_batch", effective_batch);
    v("status", status);
  }
};

/// run.json's keys for what every kind records.
Json to_json(const RunRecord& record);

/// The session's end in a run's record: its status and how far the optimisation got.
void record_training(const TrainSummary& summary, RunRecord& record);

/// The config a session trains with. New run: `config` parsed. Resume: the saved
/// config.json, or `config` when given, which may change only what check_resume_changes
/// allows. `parse(json, source)` builds the config struct; `to_json` must be found for it.
template <class Config, class Parse>
Config resolve_run_config(const Json& config, const std::string& source, bool resume,
                          const RunStart& run, Parse parse) {
  if (!resume) return parse(config, source);
  const Config saved = parse(run.saved_config, run.config_path);
  Config resolved = config.is_null() ? saved : parse(config, source);
  check_resume_changes(to_json(saved), to_json(resolved), source, run.config_path);
  return resolved;
}

/// One JSON object per line. Each append rewrites the file atomically, so a crash never
/// leaves a torn line; runs log at most a few thousand lines.
class MetricsLog {
 public:
  /// Opens `path`; with `keep_through_step` >= 0 keeps the existing lines whose "step" is at
  /// most that (a resume drops what the interrupted session logged after its checkpoint);
  /// otherwise starts empty.
  MetricsLog(std::string path, int64_t keep_through_step = -1);
  /// `record` must hold "step", "epoch" and "loss".
  void append(const Json& record);
  const std::vector<Json>& records() const { return records_; }

 private:
  void flush() const;
  std::string path_;
  std::vector<Json> records_;
};

/// Reads every line of a metrics.jsonl file.
std::vector<Json> read_metrics(const std::string& path);

}  // namespace craft::train
