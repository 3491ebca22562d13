#include "train/sweep.h"

#include <cmath>
#include <cstdio>
#include <set>

#include "core/fs.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"

namespace craft {

namespace {

std::string dir_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

struct Stat {
  double mean = 0.0;
  double std = 0.0;
};

Stat stat_of(const std::vector<double>& v) {
  Stat s;
  if (v.empty()) return s;
  for (const double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    double ss = 0.0;
    for (const double x : v) ss += (x - s.mean) * (x - s.mean);
    // Sample standard deviation over seeds.
    s.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  }
  return s;
}

Json stat_json(const std::vector<double>& v) {
  const Stat s = stat_of(v);
  return {{"mean", s.mean}, {"std", s.std}, {"n", v.size()}, {"values", v}};
}

std::string percent_pm(const Json& stat) {
  char text[64];
  std::snprintf(text, sizeof text, "%.1f ± %.1f %%", 100.0 * stat.at("mean").get<double>(),
                100.0 * stat.at("std").get<double>());
  return text;
}

std::string run_dir_of(const std::string& out_dir, const SweepRun& run) {
  return run_file(run_file(out_dir, "runs"), run.id);
}

}  // namespace

void SweepConfig::validate(const std::string& source) const {
  if (variants.empty()) config_value_error(source, "variants", "at least one variant", "[]");
  std::set<std::string> names;
  for (const auto& v : variants) {
    if (v.name.empty() || v.name.find('/') != std::string::npos) {
      config_value_error(source, "variants[].name", "a non-empty name without '/'",
                         "'" + v.name + "'");
    }
    if (!names.insert(v.name).second) {
      config_value_error(source, "variants[].name", "unique names", "'" + v.name + "' twice");
    }
  }
  if (seeds.empty()) config_value_error(source, "seeds", "at least one seed", "[]");
}

SweepConfig sweep_config_from_json(const Json& json, const std::string& source,
                                   const std::string& base_dir) {
  SweepConfig c;
  JsonFields f(json, "", source);
  f.get("seeds", c.seeds);
  f.get("set", c.set);
  const Json& variants = f.raw("variants");
  if (!variants.is_array()) {
    config_value_error(source, "variants", "a list of {name, config, set}", variants.dump());
  }
  for (size_t i = 0; i < variants.size(); ++i) {
    JsonFields v(variants[i], "variants[" + std::to_string(i) + "]", source);
    SweepVariant variant;
    v.get("name", variant.name);
    v.get("config", variant.config);
    v.get("set", variant.set);
    v.finish();
    if (variant.config.empty()) {
      config_value_error(source, v.path_of("config"), "a config file path", "nothing");
    }
    if (variant.config.front() != '/') variant.config = base_dir + "/" + variant.config;
    c.variants.push_back(std::move(variant));
  }
  f.finish();
  c.validate(source);
  return c;
}

SweepConfig load_sweep_config(const std::string& path) {
  return sweep_config_from_json(load_json_file(path), path, dir_of(path));
}

std::vector<SweepRun> sweep_runs(const SweepConfig& config) {
  std::vector<SweepRun> runs;
  for (size_t v = 0; v < config.variants.size(); ++v) {
    for (const int64_t seed : config.seeds) {
      runs.push_back({config.variants[v].name + "-seed" + std::to_string(seed), v, seed});
    }
  }
  return runs;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      size_t used_i = 0;
      size_t used_n = 0;
      const int i = std::stoi(text.substr(0, slash), &used_i);
      const int n = std::stoi(text.substr(slash + 1), &used_n);
      if (used_i == slash && used_n == text.size() - slash - 1 && n >= 1 && i >= 0 && i < n) {
        return {i, n};
      }
    }
  } catch (const std::exception&) {
  }
  throw UsageError("--shard: expected i/n with 0 <= i < n (e.g. 0/4), found '" + text + "'");
}

Json run_sweep(const SweepConfig& config, const SweepOptions& options) {
  if (options.merge_only) return merge_sweep(config, options.out_dir);
  if (options.data_dir.empty()) throw UsageError("--data: expected a dataset folder, found none");
  make_dirs(run_file(options.out_dir, "runs"));
  const auto runs = sweep_runs(config);
  for (size_t k = 0; k < runs.size(); ++k) {
    if (static_cast<int>(k % static_cast<size_t>(options.shard_count)) != options.shard_index)
      continue;
    const SweepRun& run = runs[k];
    const std::string dir = run_dir_of(options.out_dir, run);
    if (path_exists(run_file(dir, "eval.json"))) continue;
    const SweepVariant& variant = config.variants[run.variant];
    std::vector<std::string> overrides = {"data.cache_dir=\"" + run_file(options.out_dir, "cache") +
                                          "\""};
    overrides.insert(overrides.end(), config.set.begin(), config.set.end());
    overrides.insert(overrides.end(), variant.set.begin(), variant.set.end());
    overrides.insert(overrides.end(), options.overrides.begin(), options.overrides.end());
    overrides.push_back("train.seed=" + std::to_string(run.seed));
    const Json run_config = load_config(variant.config, overrides);
    EstimatorTrainOptions train;
    train.data_dir = options.data_dir;
    train.out_dir = dir;
    train.resume = path_exists(run_file(dir, kRunLastCheckpoint));
    train.progress = options.progress;
    train.cli_threads = options.cli_threads;
    std::fprintf(stderr, "craft sweep: run %zu/%zu %s%s\n", k + 1, runs.size(), run.id.c_str(),
                 train.resume ? " (resuming)" : "");
    train_estimator_run(run_config, variant.config, train);
    EstimatorEvalOptions eval;
    eval.run_dir = dir;
    eval.data_dir = options.data_dir;
    eval.progress = options.progress;
    evaluate_estimator_run(eval);
  }
  return merge_sweep(config, options.out_dir);
}

Json merge_sweep(const SweepConfig& config, const std::string& out_dir) {
  const auto runs = sweep_runs(config);
  Json variants = Json::array();
  std::vector<std::string> missing;
  std::set<std::string> splits;
  for (size_t v = 0; v < config.variants.size(); ++v) {
    std::vector<double> accuracy, recall, precision, train_time, latency, alarms, detection;
    std::vector<int64_t> seeds_done;
    int64_t num_params = 0;
    std::vector<std::vector<int64_t>> confusion(3, std::vector<int64_t>(3, 0));
    for (const auto& run : runs) {
      if (run.variant != v) continue;
      const std::string dir = run_dir_of(out_dir, run);
      if (!path_exists(run_file(dir, "eval.json")) || !path_exists(run_file(dir, kRunInfoFile))) {
        missing.push_back(run.id);
        continue;
      }
      const Json eval = load_json_file(run_file(dir, "eval.json"));
      const Json info = load_json_file(run_file(dir, kRunInfoFile));
      splits.insert(load_json_file(run_file(dir, kRunSplitFile)).dump());
      seeds_done.push_back(run.seed);
      accuracy.push_back(eval.at("accuracy").get<double>());
      recall.push_back(eval.at("recall").at("failure").get<double>());
      precision.push_back(eval.at("precision").at("failure").get<double>());
      train_time.push_back(info.value("train_time_s", 0.0) + info.value("dataset_time_s", 0.0));
      num_params = eval.at("num_params").get<int64_t>();
      const auto m = eval.at("confusion").get<std::vector<std::vector<int64_t>>>();
      for (size_t i = 0; i < 3; ++i) {
        for (size_t j = 0; j < 3; ++j) confusion[i][j] += m[i][j];
      }
      if (eval.contains("online")) {
        const Json& o = eval.at("online");
        if (!o.at("failure_latency_ms").at("median").is_null()) {
          latency.push_back(o.at("failure_latency_ms").at("median").get<double>());
        }
        if (!o.at("false_failure_alarms_per_min").is_null()) {
          alarms.push_back(o.at("false_failure_alarms_per_min").get<double>());
        }
        if (!o.at("failure_detection_rate").is_null()) {
          detection.push_back(o.at("failure_detection_rate").get<double>());
        }
      }
    }
    variants.push_back({{"name", config.variants[v].name},
                        {"config", config.variants[v].config},
                        {"seeds", seeds_done},
                        {"num_params", num_params},
                        {"accuracy", stat_json(accuracy)},
                        {"failure_recall", stat_json(recall)},
                        {"failure_precision", stat_json(precision)},
                        {"train_time_s", stat_json(train_time)},
                        {"online_median_latency_ms", stat_json(latency)},
                        {"online_false_alarms_per_min", stat_json(alarms)},
                        {"online_detection_rate", stat_json(detection)},
                        {"confusion_sum", confusion}});
  }
  const Json summary = {
      {"variants", variants}, {"missing", missing}, {"same_split", splits.size() <= 1}};
  write_json_atomic(run_file(out_dir, "summary.json"), summary);

  std::string md =
      "# Estimator sweep\n\nHeld-out episodes, one split for every run; mean ± std over seeds.\n\n";
  md +=
      "| variant | seeds | params | accuracy | failure recall | failure precision | train time (s) "
      "| online median latency (ms) | false alarms / min |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& v : variants) {
    char row[512];
    std::snprintf(
        row, sizeof row, "| %s | %zu | %lld | %s | %s | %s | %.0f ± %.0f | %.0f | %.3f |\n",
        v.at("name").get<std::string>().c_str(), v.at("seeds").size(),
        static_cast<long long>(v.at("num_params").get<int64_t>()),
        percent_pm(v.at("accuracy")).c_str(), percent_pm(v.at("failure_recall")).c_str(),
        percent_pm(v.at("failure_precision")).c_str(),
        v.at("train_time_s").at("mean").get<double>(), v.at("train_time_s").at("std").get<double>(),
        v.at("online_median_latency_ms").at("mean").get<double>(),
        v.at("online_false_alarms_per_min").at("mean").get<double>());
    md += row;
  }
  md +=
      "\nConfusion matrices summed over seeds (rows = truth, columns = prediction; "
      "no-contact, success, failure):\n\n";
  for (const auto& v : variants) {
    md += "**" + v.at("name").get<std::string>() +
          "**\n\n| true \\ pred | no-contact | success | failure |\n|---|---|---|---|\n";
    const char* labels[] = {"no-contact", "success", "failure"};
    const auto m = v.at("confusion_sum").get<std::vector<std::vector<int64_t>>>();
    for (size_t i = 0; i < 3; ++i) {
      md += std::string("| ") + labels[i];
      for (size_t j = 0; j < 3; ++j) md += " | " + std::to_string(m[i][j]);
      md += " |\n";
    }
    md += "\n";
  }
  if (!missing.empty()) {
    md += "Runs not finished yet: ";
    for (size_t i = 0; i < missing.size(); ++i) md += (i ? ", " : "") + missing[i];
    md += "\n";
  }
  write_file_atomic(run_file(out_dir, "summary.md"), md);
  return summary;
}

}  // namespace craft
