// craft train --config FILE --data DIR --out RUN [--set k=v ...] [--resume] [--nproc N]:
// trains the model a config describes: an affordance estimator ("kind": "estimator") or a
// policy ("policy"). --nproc N, or a launcher's RANK/WORLD_SIZE (torchrun, Slurm, mpirun),
// trains data-parallel (docs/training.md).

#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "cli.h"
#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/interrupt.h"
#include "core/text.h"
#include "distributed/group.h"
#include "distributed/launcher.h"
#include "distributed/world.h"
#include "estimator/estimator_config.h"
#include "train/estimator_run.h"
#include "train/policy_run.h"
#include "train/run_folder.h"

namespace craft::cli {

namespace {

struct Args {
  std::string config;
  std::string data;
  std::string out;
  std::vector<std::string> set;
  bool resume = false;
  int64_t stop_after = 0;
  std::string init;
  bool init_partial = false;
  int nproc = 1;
  double dist_timeout_s = 120.0;
};

/// 0 for a run that ended as asked; for one a stop signal interrupted, the signal's exit status
/// (128 + signal: 130 for SIGINT) and, from rank 0, the line saying how to resume it.
int interrupted_status(const Json& run, const std::string& dir, bool first) {
  if (run.value("status", "") != "interrupted") return 0;
  const int signal = run.value("interrupted_by", "") == "SIGTERM" ? SIGTERM : SIGINT;
  if (!first) return 128 + signal;
  std::fprintf(stderr,
               "craft train: interrupted by %s at step %lld of %lld; last.pt is saved: craft train "
               "--out %s --resume continues the run\n",
               run.value("interrupted_by", "").c_str(),
               static_cast<long long>(run.value("steps", int64_t{0})),
               static_cast<long long>(run.value("total_steps", int64_t{0})), dir.c_str());
  return 128 + signal;
}

/// The run in one line: where it is, how far it got, its best validation, and where the rest is.
std::string run_summary(const Json& run, const std::string& dir) {
  char line[512];
  const bool policy = run.value("kind", "") == "policy";
  const std::string best =
      policy ? "best validation loss " + number_text(run.value("best_val_loss", 0.0))
             : "best score " + percent_text(run.value("best_score", 0.0));
  std::snprintf(line, sizeof line,
                "trained %s %s into %s: %lld/%lld steps (%s) in %s, %s at step %lld, world size "
                "%d; %s/run.json has the rest",
                run.value("kind", "").c_str(), run.value("model", "").c_str(), dir.c_str(),
                static_cast<long long>(run.value("steps", int64_t{0})),
                static_cast<long long>(run.value("total_steps", int64_t{0})),
                run.value("status", "").c_str(),
                format_duration(run.value("train_time_s", 0.0)).c_str(), best.c_str(),
                static_cast<long long>(run.value("best_step", int64_t{0})),
                run.value("world_size", 1), dir.c_str());
  return line;
}

// One training session of this process, alone or as one rank (`first`: rank 0 or alone).
int train(Args& args, const CommandTable& table, distributed::DistributedGroup* group, bool first) {
  if (args.config.empty() && !args.resume) {
    throw UsageError("--config: expected a config file (required without --resume)");
  }
  std::string source = args.config;
  Json config;
  if (!args.config.empty()) {
    config = load_config(args.config, args.set);
  } else if (!args.set.empty()) {
    source = run_file(args.out, kRunConfigFile);
    config = load_config(source, args.set);
  }
  const std::string kind =
      config.is_null() ? estimator::config_kind(load_json_file(run_file(args.out, kRunConfigFile)),
                                                run_file(args.out, kRunConfigFile))
                       : estimator::config_kind(config, source);
  if (args.resume && (!args.init.empty() || args.init_partial)) {
    throw UsageError("--init: cannot be combined with --resume (the run's last.pt is used)");
  }
  train::TrainRunOptions options;
  options.data_dir = args.data;
  options.out_dir = args.out;
  options.resume = args.resume;
  options.progress = !table.globals().quiet && first;
  options.cli_threads = table.globals().threads;
  options.stop_at_step = args.stop_after;
  options.group = group;
  if (kind == "policy") {
    if (args.init_partial && args.init.empty() &&
        config.value("/init/from"_json_pointer, "").empty()) {
      throw UsageError("--init-partial: expected --init (or init.from in the config), found none");
    }
    if (!args.init.empty()) config["init"]["from"] = args.init;
    if (args.init_partial) config["init"]["partial"] = true;
    const Json result = train::to_json(train::train_policy_run(config, source, options));
    if (first) std::cout << run_summary(result, args.out) << "\n";
    return interrupted_status(result, args.out, first);
  }
  if (!args.init.empty() || args.init_partial) {
    throw NotImplementedError("--init: fine-tuning an estimator");
  }
  const Json result = to_json(train::train_estimator_run(config, source, options));
  if (first) std::cout << run_summary(result, args.out) << "\n";
  return interrupted_status(result, args.out, first);
}

// --nproc N: the same command line without --nproc, N times, as the ranks of one world.
int launch_workers(const GlobalOptions& globals, int nproc, double timeout_s) {
  distributed::LocalLaunch launch;
  launch.nproc = nproc;
  launch.grace_s = timeout_s;
  launch.argv.push_back("/proc/self/exe");
  for (size_t i = 1; i < globals.argv.size(); ++i) {
    const std::string& word = globals.argv[i];
    if (word == "--nproc") {
      ++i;
      continue;
    }
    if (word.rfind("--nproc=", 0) == 0) continue;
    launch.argv.push_back(word);
  }
  if (globals.threads == 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    launch.threads_per_worker = std::max(1, cores / nproc);
  }
  return distributed::launch_local_workers(launch);
}

}  // namespace

void register_train(CLI::App& root, CommandTable& table) {
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "train", "Train an estimator (or a policy) from a config into a run folder");
  app->add_option("--config", args->config,
                  "run config (configs/estimator_cwt_cnn.json, ...); with --resume the run's "
                  "config.json is used when omitted");
  app->add_option("--data", args->data,
                  "dataset folder of episode files (with --resume: the run's when omitted)");
  app->add_option("--out", args->out, "run folder: must be new or empty unless --resume")
      ->required();
  app->add_option("--set", args->set, "override a config value, e.g. --set train.steps=200")
      ->take_all();
  app->add_flag("--resume", args->resume,
                "continue the interrupted run in --out from last.pt (model, optimizer, RNG)");
  app->add_option("--stop-after", args->stop_after,
                  "stop after this optimizer step (last.pt saved; continue with --resume); "
                  "0 = train to the end")
      ->capture_default_str();
  app->add_option("--init", args->init,
                  "policies: fine-tune from this run folder's last.pt (or this checkpoint "
                  "file); the model config must match, optimizer and schedule start afresh "
                  "(the config's init.from)");
  app->add_flag("--init-partial", args->init_partial,
                "with --init: copy only the tensors whose name and shape match the config's "
                "model (e.g. CACT(SA) to CACT(SA+RA)); run.json lists the fresh ones "
                "(init.partial)");
  app->add_option("--nproc", args->nproc,
                  "data-parallel: start this many worker processes on this machine (ranks of "
                  "one world over Gloo, or NCCL on CUDA); 1 = this process alone")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app->add_option("--dist-timeout", args->dist_timeout_s,
                  "data-parallel: seconds before a rank that never joined, died or stopped "
                  "answering ends every rank with an error naming it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  table.add(app, [args, &table]() {
    const std::optional<distributed::WorldSpec> world = distributed::world_from_environment();
    if (args->nproc > 1) {
      if (world) {
        throw UsageError("--nproc: expected no launcher around it, found RANK/WORLD_SIZE set by " +
                         world->launcher + " (drop --nproc or the launcher)");
      }
      return launch_workers(table.globals(), args->nproc, args->dist_timeout_s);
    }
    std::unique_ptr<distributed::DistributedGroup> group;
    if (world && world->world_size > 1) {
      group = std::make_unique<distributed::DistributedGroup>(*world, args->dist_timeout_s);
    }
    const bool first = group == nullptr || group->rank() == 0;
    // Ctrl-C and SIGTERM end the run after its current step, with last.pt saved.
    install_stop_handlers(first);
    try {
      return train(*args, table, group.get(), first);
    } catch (const InterruptedError& e) {
      if (first) std::fprintf(stderr, "craft train: %s\n", e.what());
      return 128 + e.signal();
    } catch (const UsageError&) {
      throw;
    } catch (const NotImplementedError&) {
      throw;
    } catch (const Error& e) {
      const std::string what = e.what();
      if (first || what.rfind("rank ", 0) == 0) throw;
      throw Error("rank " + std::to_string(group->rank()) + " of " +
                  std::to_string(group->world_size()) + ": " + what);
    }
  });
}

}  // namespace craft::cli
