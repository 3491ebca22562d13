// Every config kind through its JSON parser, as the programs load them (from a file). The first
// byte picks the kind, the rest is the file. A config that parses is written back (to_json, or
// the kind's writer) and parsed again: what CRAFT writes, CRAFT must read.

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "estimator/estimator_config.h"
#include "export/export.h"
#include "fuzz_util.h"
#include "policy/normalization.h"
#include "policy/policy_config.h"
#include "runtime/bundle.h"
#include "runtime/mode_switch.h"
#include "runtime/recovery.h"
#include "runtime/sensor_health.h"
#include "sim/sim_config.h"
#include "train/policy_run.h"
#include "train/split.h"
#include "train/sweep.h"
#include "train/train_config.h"

namespace craft::fuzz {
namespace {

/// Parses the file at `path` and returns the parsed config as its JSON.
using Parser = std::function<Json(const std::string& path)>;

struct Kind {
  const char* name;
  Parser parse;
};

Json recovery_round_trip(const std::string& path) {
  const auto trajectory = runtime::load_recovery_trajectory(path);
  const std::string copy = scratch_dir() + "/recovery_written.json";
  runtime::save_recovery_trajectory(copy, trajectory);
  runtime::load_recovery_trajectory(copy);
  return Json();  // checked here: the writer's file is not a JSON config to re-read as one
}

const Kind kKinds[] = {
    {"estimator",
     [](const std::string& p) {
       return train::to_json(train::estimator_training_config_from_json(load_json_file(p), p));
     }},
    {"policy",
     [](const std::string& p) {
       return train::to_json(train::policy_training_config_from_json(load_json_file(p), p));
     }},
    {"sim", [](const std::string& p) { return to_json(sim::load_sim_config(p)); }},
    {"sweep", [](const std::string& p) { return to_json(train::load_sweep_config(p)); }},
    {"export", [](const std::string& p) { return to_json(exporting::load_export_config(p)); }},
    {"split", [](const std::string& p) { return to_json(train::read_split(p)); }},
    {"trainer",
     [](const std::string& p) {
       return to_json(train::trainer_config_from_json(load_json_file(p), p));
     }},
    {"norm_stats",
     [](const std::string& p) {
       return to_json(policy::norm_stats_from_json(load_json_file(p), p));
     }},
    {"mode_switch",
     [](const std::string& p) {
       return to_json(
           parse_fields<runtime::ModeSwitchConfig>(JsonFields(load_json_file(p), "", p)));
     }},
    {"policy_init",
     [](const std::string& p) {
       return to_json(train::policy_init_record_from_json(load_json_file(p), p));
     }},
    {"tensor_shapes",
     [](const std::string& p) {
       return runtime::to_json(runtime::tensor_shapes_from_json(load_json_file(p), p));
     }},
    {"recovery", recovery_round_trip},
    {"sensor_health",
     [](const std::string& p) {
       return to_json(parse_fields<runtime::SensorHealthConfig>(
           JsonFields(load_json_file(p), "sensor_health", p)));
     }},
};

/// "<assignment>\n<json>": one --set override applied to a config file.
void fuzz_override(const std::string& text) {
  const size_t newline = text.find('\n');
  const std::string assignment = text.substr(0, newline);
  const std::string body = newline == std::string::npos ? "{}" : text.substr(newline + 1);
  try {
    load_config(write_scratch_file("config.json", body), {assignment});
  } catch (const Error&) {
  }
}

}  // namespace

int fuzz_config(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  constexpr size_t kCount = std::size(kKinds);
  const size_t pick = data[0] % (kCount + 1);
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (pick == kCount) {
    fuzz_override(text);
    return 0;
  }
  const Kind& kind = kKinds[pick];
  Json parsed;
  try {
    parsed = kind.parse(write_scratch_file(std::string(kind.name) + ".json", text));
  } catch (const Error&) {
    return 0;
  }
  if (parsed.is_null()) return 0;
  const std::string written =
      write_scratch_file(std::string(kind.name) + "_written.json", parsed.dump(2));
  try {
    kind.parse(written);
  } catch (const Error& e) {
    std::fprintf(stderr, "fuzz_config: %s config refused what its to_json wrote: %s\n%s\n",
                 kind.name, e.what(), parsed.dump(2).c_str());
    std::abort();
  }
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_config)
