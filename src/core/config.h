#pragma once
// Config is data: plain structs with defaults, one JSON mapping each, and validate().
//
// A struct's parser reads its keys through JsonFields, which refuses a wrong type with the
// key's full path, and refuses any key that nobody read, suggesting the closest known one.
//
// Each struct names its fields once, in a member `template <class V> void fields(V& v)` that
// calls v("key", member) per field; parse_fields() and write_fields() drive it both ways, so
// the parser, the unknown-key check, to_json and the defaults cannot drift apart. A mode is an
// enum with one enum_names() table, parsed and written through that table.

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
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
  void get(const char* key, std::vector<float>& out);
  void get(const char* key, std::vector<int64_t>& out);
  void get(const char* key, std::vector<std::string>& out);
  void get(const char* key, std::map<std::string, double>& out);
  void get(const char* key, std::map<std::string, std::string>& out);
  void get(const char* key, std::map<std::string, std::vector<int64_t>>& out);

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

/// One value of an enum and its name in configs. An enum E opts in with a function found by
/// argument-dependent lookup: `constexpr std::array<EnumName<E>, N> enum_names(E)`.
template <class E>
struct EnumName {
  E value;
  const char* name;
};

/// The expected part of an enum's error: `"a" or "b"`, or `one of "a", "b", "c"`.
std::string expected_names(const std::vector<std::string>& names);

/// The enum value named `text`; Error "<source>: <path>: expected "a" or "b", found "c"".
template <class E>
E parse_enum(const std::string& text, const std::string& source, const std::string& path) {
  std::vector<std::string> names;
  for (const auto& entry : enum_names(E{})) {
    if (text == entry.name) return entry.value;
    names.emplace_back(entry.name);
  }
  config_value_error(source, path, expected_names(names), "\"" + text + "\"");
}

/// The config name of `value`.
template <class E>
const char* enum_name(E value) {
  for (const auto& entry : enum_names(E{})) {
    if (entry.value == value) return entry.name;
  }
  throw Error("enum value " + std::to_string(static_cast<int>(value)) + " has no name");
}

class FieldReader;
class FieldWriter;

template <class T, class = void>
struct HasFields : std::false_type {};
template <class T>
struct HasFields<T, std::void_t<decltype(&T::template fields<FieldWriter>)>> : std::true_type {};

template <class C>
void read_fields(JsonFields& fields, C& config);
template <class C>
Json write_fields(const C& config);

// How one field is read: a plain value through JsonFields::get, an enum by name, a raw Json as
// given, a struct with fields() as a nested object. A module adds its own value types (a range,
// say) with overloads of read_value/write_value next to the type.
template <class T>
auto read_value(JsonFields& fields, const char* key, T& out) -> decltype(fields.get(key, out)) {
  fields.get(key, out);
}
template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
void read_value(JsonFields& fields, const char* key, E& out) {
  std::string text = enum_name(out);
  fields.get(key, text);
  out = parse_enum<E>(text, fields.source(), fields.path_of(key));
}
inline void read_value(JsonFields& fields, const char* key, Json& out) {
  if (fields.has(key)) out = fields.raw(key);
}
template <class C, std::enable_if_t<HasFields<C>::value, int> = 0>
void read_value(JsonFields& fields, const char* key, C& out) {
  JsonFields nested = fields.object(key);
  read_fields(nested, out);
  nested.finish();
}

/// A list of structs with fields(): each item an object, named "key[i]" in messages.
template <class C, std::enable_if_t<HasFields<C>::value, int> = 0>
void read_value(JsonFields& fields, const char* key, std::vector<C>& out) {
  if (!fields.has(key)) return;
  const Json& items = fields.raw(key);
  if (!items.is_array()) {
    config_value_error(fields.source(), fields.path_of(key), "a list of objects", items.dump());
  }
  out.assign(items.size(), C{});
  for (size_t i = 0; i < items.size(); ++i) {
    JsonFields item(items[i], fields.path_of(key) + "[" + std::to_string(i) + "]", fields.source());
    read_fields(item, out[i]);
    item.finish();
  }
}

template <class T, std::enable_if_t<!std::is_enum_v<T> && !HasFields<T>::value, int> = 0>
Json write_value(const T& value) {
  return Json(value);
}
template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
Json write_value(const E& value) {
  return enum_name(value);
}
template <class C, std::enable_if_t<HasFields<C>::value, int> = 0>
Json write_value(const C& config) {
  return write_fields(config);
}
template <class C, std::enable_if_t<HasFields<C>::value, int> = 0>
Json write_value(const std::vector<C>& items) {
  Json json = Json::array();
  for (const C& item : items) json.push_back(write_fields(item));
  return json;
}

/// The visitor that fields() calls to read: each key from the JsonFields.
class FieldReader {
 public:
  explicit FieldReader(JsonFields& fields) : fields_(fields) {}
  template <class T>
  void operator()(const char* key, T& out) {
    read_value(fields_, key, out);
  }

 private:
  JsonFields& fields_;
};

/// The visitor that fields() calls to write: each key into one JSON object.
class FieldWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    json_[key] = write_value(value);
  }
  Json take() { return std::move(json_); }

 private:
  Json json_ = Json::object();
};

/// Reads every field `config.fields()` names that `fields` holds; missing keys keep defaults.
template <class C>
void read_fields(JsonFields& fields, C& config) {
  FieldReader reader(fields);
  config.fields(reader);
}

/// Every field `config.fields()` names, as one JSON object.
template <class C>
Json write_fields(const C& config) {
  FieldWriter writer;
  // fields() serves both directions, so it takes a mutable struct; the writer only reads it.
  const_cast<C&>(config).fields(writer);
  return writer.take();
}

/// A struct with fields() as JSON. A struct whose JSON adds to its fields declares its own
/// non-template to_json in the struct's own header, so that every caller sees it and overload
/// resolution prefers it.
template <class C, std::enable_if_t<HasFields<C>::value, int> = 0>
Json to_json(const C& config) {
  return write_fields(config);
}

/// Reads a C from `fields`, refuses keys it does not name, then validates it.
template <class C>
C parse_fields(JsonFields fields) {
  C config;
  read_fields(fields, config);
  fields.finish();
  config.validate(fields.source());
  return config;
}

/// Parses a JSON file. Error names the file and the line and column of a syntax error.
Json load_json_file(const std::string& path);

/// Applies one `a.b.c=value` override. The value is parsed as JSON when it is valid JSON
/// (numbers, true/false, null, arrays, quoted strings), and taken as a plain string otherwise.
/// Intermediate objects are created; a scalar in the way is an error.
/// Errors are OptionError on the field "overrides", naming the assignment.
void apply_override(Json& config, const std::string& assignment);
void apply_overrides(Json& config, const std::vector<std::string>& assignments);

/// Loads `path` (or starts from {} when empty) and applies the overrides in order.
Json load_config(const std::string& path, const std::vector<std::string>& overrides);

/// Intra-op threads and device: shared by every command that runs torch.
struct ComputeConfig {
  int threads = 0;             ///< intra-op threads; 0 = every core (CRAFT_NUM_THREADS overrides)
  std::string device = "cpu";  ///< "cpu", "cuda" or "auto" (cuda when the linked libtorch has it)
  template <class V>
  void fields(V& v) {
    v("threads", threads);
    v("device", device);
  }
  void validate(const std::string& source = "") const;
};

}  // namespace craft
