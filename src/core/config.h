#pragma once
// Config is data: plain structs with defaults, one JSON mapping each, and validate().
//
// A struct's parser reads its keys through JsonFields, which refuses a wrong type with the
// key's full path, and refuses any key that nobody read, suggesting the closest known one.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace craft {

using Json = nlohmann::json;

/// Reads one JSON object field by field. `where` is the dotted path of the object ("train"),
/// `source` the file it came from (for messages).
class JsonFields {
 public:
  JsonFields(const Json& object, std::string where, std::string source = "");

  /// Reads `key` into `out` when present; a missing key keeps the default already in `out`.
  void get(const char* key, bool& out);
  void get(const char* key, int& out);
  void get(const char* key, int64_t& out);
  void get(const char* key, uint64_t& out);
  void get(const char* key, double& out);
  void get(const char* key, std::string& out);
  void get(const char* key, std::vector<double>& out);
  void get(const char* key, std::vector<int64_t>& out);
  void get(const char* key, std::vector<std::string>& out);

  /// A nested object (marks `key` as known). Returns an empty object when absent.
  JsonFields object(const char* key);
  /// Whether `key` is present (marks it as known).
  bool has(const char* key);
  /// The raw value of `key` (marks it as known); null when absent.
  const Json& raw(const char* key);

  /// Throws Error naming the first key that was never read, with a suggestion.
  void finish() const;

  /// "train.steps" for key "steps".
  std::string path_of(const char* key) const;
  /// The object's own path ("train"), "" at the top level.
  const std::string& where() const { return where_; }
  const std::string& source() const { return source_; }

 private:
  [[noreturn]] void type_error(const char* key, const char* expected) const;
  const Json* find(const char* key);

  Json object_;
  std::string where_;
  std::string source_;
  std::set<std::string> known_;
};

/// Throws Error "<source>: <path>: expected <constraint>, found <value>".
[[noreturn]] void config_value_error(const std::string& source, const std::string& path,
                                     const std::string& expected, const std::string& found);

/// Parses a JSON file. Error names the file and the line and column of a syntax error.
Json load_json_file(const std::string& path);

/// Applies one `a.b.c=value` override. The value is parsed as JSON when it is valid JSON
/// (numbers, true/false, null, arrays, quoted strings), and taken as a plain string otherwise.
/// Intermediate objects are created; a scalar in the way is an error.
void apply_override(Json& config, const std::string& assignment);
void apply_overrides(Json& config, const std::vector<std::string>& assignments);

/// Loads `path` (or starts from {} when empty) and applies `--set` overrides.
Json load_config(const std::string& path, const std::vector<std::string>& overrides);

/// Intra-op threads and device: shared by every command that runs torch.
struct ComputeConfig {
  int threads = 0;             ///< intra-op threads; 0 = every core (CRAFT_NUM_THREADS overrides)
  std::string device = "cpu";  ///< "cpu", "cuda" or "auto" (cuda when the linked libtorch has it)
  void validate(const std::string& source = "") const;
};
ComputeConfig compute_config_from_json(JsonFields fields);
Json to_json(const ComputeConfig& config);

/// The optimisation loop settings shared by every trainer.
struct TrainConfig {
  int64_t steps = 1000;  ///< optimizer steps (used when epochs == 0)
  int64_t epochs = 0;    ///< passes over the training set; > 0 overrides steps
  int64_t batch_size = 32;
  int64_t log_every = 50;  ///< steps between metrics.jsonl lines
  int64_t eval_every = 0;  ///< steps between validations; 0 = once per epoch
  double lr = 1e-3;
  double weight_decay = 1e-4;
  double grad_clip_norm = 10.0;  ///< 0 disables clipping
  uint64_t seed = 0;
  void validate(const std::string& source = "") const;
};
TrainConfig train_config_from_json(JsonFields fields);
Json to_json(const TrainConfig& config);

/// TrainConfig plus the loop settings only the trainer reads.
struct TrainerConfig {
  TrainConfig base;
  std::string schedule = "cosine";  ///< learning rate: "constant" or "cosine" (to 0 at the end)
  int64_t warmup_steps = 0;         ///< linear warm-up from 0 before the schedule
  int64_t save_every = 0;           ///< steps between last.pt saves; 0 = at each validation
  void validate(const std::string& source = "") const;
};
/// Parses the "train" object: TrainConfig's keys plus schedule, warmup_steps, save_every.
TrainerConfig trainer_config_from_json(const Json& train, const std::string& source = "");
Json to_json(const TrainerConfig& config);

}  // namespace craft
