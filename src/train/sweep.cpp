#include "train/sweep.h"

#include <cmath>
#include <cstdio>
#include <set>

#include "core/fs.h"
#include "core/text.h"
#include "domain/episode.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"

namespace craft::train {

namespace {

std::string dir_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

SeedStats stats_of(std::vector<double> values) {
  SeedStats s;
  s.values = std::move(values);
  const std::vector<double>& v = s.values;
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

Json to_json(const SeedStats& s) {
  return {{"mean", s.mean}, {"std", s.std}, {"n", s.values.size()}, {"values", s.values}};
}

std::string percent_pm(const SeedStats& s) {
  char text[64];
  std::snprintf(text, sizeof text, "%.1f ± %.1f %%", 100.0 * s.mean, 100.0 * s.std);
  return text;
}

std::string run_dir_of(const std::string& out_dir, const SweepRun& run) {
  return run_file(run_file(out_dir, "runs"), run.id);
}

}  // namespace

void SweepConfig::validate(const std::string& source) const {
  if (variants.empty()) config_value_error(source, "variants", "at least one variant", "[]");
  std::set<std::string> names;
  for (size_t i = 0; i < variants.size(); ++i) {
    const SweepVariant& v = variants[i];
    const std::string item = "variants[" + std::to_string(i) + "]";
    if (v.config.empty())
      config_value_error(source, item + ".config", "a config file path", "nothing");
    if (v.name.empty() || v.name.find('/') != std::string::npos) {
      config_value_error(source, item + ".name", "a non-empty name without '/'",
                         "'" + v.name + "'");
    }
    if (!names.insert(v.name).second) {
      config_value_error(source, item + ".name", "unique names", "'" + v.name + "' twice");
    }
  }
  if (seeds.empty()) config_value_error(source, "seeds", "at least one seed", "[]");
}

SweepConfig load_sweep_config(const std::string& given) {
  const std::string path = config_file_path(given);
  SweepConfig c = parse_fields<SweepConfig>(JsonFields(load_json_file(path), "", path));
  for (SweepVariant& variant : c.variants) {
    if (variant.config.front() != '/') variant.config = dir_of(path) + "/" + variant.config;
  }
  return c;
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
  throw OptionError("shard", "expected i/n with 0 <= i < n (e.g. 0/4), found '" + text + "'");
}

SweepSummary run_sweep(const SweepConfig& config, const SweepOptions& options) {
  const std::string& out_dir = options.run.out_dir;
  if (options.merge_only) return merge_sweep(config, out_dir);
  if (options.run.data_dir.empty())
    throw OptionError("data_dir", "expected a dataset folder, found none");
  make_dirs(run_file(out_dir, "runs"));
  const auto runs = sweep_runs(config);
  for (size_t k = 0; k < runs.size(); ++k) {
    if (static_cast<int>(k % static_cast<size_t>(options.shard_count)) != options.shard_index)
      continue;
    const SweepRun& run = runs[k];
    const std::string dir = run_dir_of(out_dir, run);
    if (path_exists(run_file(dir, "eval.json"))) continue;
    const SweepVariant& variant = config.variants[run.variant];
    std::vector<std::string> overrides = {"data.cache_dir=\"" + run_file(out_dir, "cache") + "\""};
    overrides.insert(overrides.end(), config.set.begin(), config.set.end());
    overrides.insert(overrides.end(), variant.set.begin(), variant.set.end());
    overrides.insert(overrides.end(), options.overrides.begin(), options.overrides.end());
    overrides.push_back("train.seed=" + std::to_string(run.seed));
    const Json run_config = load_config(variant.config, overrides);
    TrainRunOptions train = options.run;
    train.out_dir = dir;
    train.resume = path_exists(run_file(dir, kRunLastCheckpoint));
    std::fprintf(stderr, "craft sweep: run %zu/%zu %s%s\n", k + 1, runs.size(), run.id.c_str(),
                 train.resume ? " (resuming)" : "");
    train_estimator_run(run_config, variant.config, train);
    EstimatorEvalOptions eval;
    eval.run_dir = dir;
    eval.data_dir = options.run.data_dir;
    eval.progress = options.run.progress;
    evaluate_estimator_run(eval);
  }
  return merge_sweep(config, out_dir);
}

namespace {

/// The scores of one variant's finished runs; the unfinished ones go to `missing`.
SweepVariantSummary summarize_variant(const SweepConfig& config, size_t v,
                                      const std::string& out_dir, std::vector<std::string>& missing,
                                      std::set<std::string>& splits) {
  std::vector<double> accuracy, recall, precision, train_time, latency, alarms, detection;
  SweepVariantSummary summary;
  summary.name = config.variants[v].name;
  summary.config = config.variants[v].config;
  summary.confusion_sum.assign(3, std::vector<int64_t>(3, 0));
  for (const auto& run : sweep_runs(config)) {
    if (run.variant != v) continue;
    const std::string dir = run_dir_of(out_dir, run);
    if (!path_exists(run_file(dir, "eval.json")) || !path_exists(run_file(dir, kRunInfoFile))) {
      missing.push_back(run.id);
      continue;
    }
    // Another shard's process may have written these: they are read back from the files.
    const Json eval = load_json_file(run_file(dir, "eval.json"));
    const Json info = load_json_file(run_file(dir, kRunInfoFile));
    splits.insert(load_json_file(run_file(dir, kRunSplitFile)).dump());
    summary.seeds.push_back(run.seed);
    accuracy.push_back(eval.at("accuracy").get<double>());
    recall.push_back(eval.at("recall").at("failure").get<double>());
    precision.push_back(eval.at("precision").at("failure").get<double>());
    train_time.push_back(info.value("train_time_s", 0.0) + info.value("dataset_time_s", 0.0));
    summary.num_params = eval.at("num_params").get<int64_t>();
    const auto m = eval.at("confusion").get<std::vector<std::vector<int64_t>>>();
    for (size_t i = 0; i < 3; ++i) {
      for (size_t j = 0; j < 3; ++j) summary.confusion_sum[i][j] += m[i][j];
    }
    if (eval.contains("online")) {
      const Json& o = eval.at("online");
      const auto add = [](const Json& value, std::vector<double>& to) {
        if (!value.is_null()) to.push_back(value.get<double>());
      };
      add(o.at("failure_latency_ms").at("median"), latency);
      add(o.at("false_failure_alarms_per_min"), alarms);
      add(o.at("failure_detection_rate"), detection);
    }
  }
  summary.accuracy = stats_of(accuracy);
  summary.failure_recall = stats_of(recall);
  summary.failure_precision = stats_of(precision);
  summary.train_time_s = stats_of(train_time);
  summary.online_median_latency_ms = stats_of(latency);
  summary.online_false_alarms_per_min = stats_of(alarms);
  summary.online_detection_rate = stats_of(detection);
  return summary;
}

std::string sweep_markdown(const SweepSummary& summary) {
  std::string md =
      "# Estimator sweep\n\nHeld-out episodes, one split for every run; mean ± std over "
      "seeds.\n\n";
  md +=
      "| variant | seeds | params | accuracy | failure recall | failure precision | train time (s) "
      "| online median latency (ms) | false alarms / min |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& v : summary.variants) {
    char row[512];
    std::snprintf(row, sizeof row,
                  "| %s | %zu | %lld | %s | %s | %s | %.0f ± %.0f | %.0f | %.3f |\n",
                  v.name.c_str(), v.seeds.size(), static_cast<long long>(v.num_params),
                  percent_pm(v.accuracy).c_str(), percent_pm(v.failure_recall).c_str(),
                  percent_pm(v.failure_precision).c_str(), v.train_time_s.mean, v.train_time_s.std,
                  v.online_median_latency_ms.mean, v.online_false_alarms_per_min.mean);
    md += row;
  }
  md +=
      "\nConfusion matrices summed over seeds (rows = truth, columns = prediction; "
      "no-contact, success, failure):\n\n";
  for (const auto& v : summary.variants) {
    md += "**" + v.name +
          "**\n\n| true \\ pred | no-contact | success | failure |\n|---|---|---|---|\n";
    for (size_t i = 0; i < 3; ++i) {
      md += std::string("| ") + affordance_name(static_cast<int>(i));
      for (size_t j = 0; j < 3; ++j) md += " | " + std::to_string(v.confusion_sum[i][j]);
      md += " |\n";
    }
    md += "\n";
  }
  if (!summary.missing.empty()) md += "Runs not finished yet: " + join(summary.missing) + "\n";
  return md;
}

}  // namespace

Json to_json(const SweepSummary& summary) {
  Json variants = Json::array();
  for (const auto& v : summary.variants) {
    variants.push_back({{"name", v.name},
                        {"config", v.config},
                        {"seeds", v.seeds},
                        {"num_params", v.num_params},
                        {"accuracy", to_json(v.accuracy)},
                        {"failure_recall", to_json(v.failure_recall)},
                        {"failure_precision", to_json(v.failure_precision)},
                        {"train_time_s", to_json(v.train_time_s)},
                        {"online_median_latency_ms", to_json(v.online_median_latency_ms)},
                        {"online_false_alarms_per_min", to_json(v.online_false_alarms_per_min)},
                        {"online_detection_rate", to_json(v.online_detection_rate)},
                        {"confusion_sum", v.confusion_sum}});
  }
  return {{"variants", variants}, {"missing", summary.missing}, {"same_split", summary.same_split}};
}

SweepSummary merge_sweep(const SweepConfig& config, const std::string& out_dir) {
  SweepSummary summary;
  std::set<std::string> splits;
  for (size_t v = 0; v < config.variants.size(); ++v) {
    summary.variants.push_back(summarize_variant(config, v, out_dir, summary.missing, splits));
  }
  summary.same_split = splits.size() <= 1;
  write_json_atomic(run_file(out_dir, "summary.json"), to_json(summary));
  write_file_atomic(run_file(out_dir, "summary.md"), sweep_markdown(summary));
  return summary;
}

}  // namespace craft::train
