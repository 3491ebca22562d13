#include "core/config.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/compute.h"
#include "core/fs.h"
#include "core/text.h"

namespace craft {

namespace {

std::string describe(const Json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

std::string prefix(const std::string& source) {
  return source.empty() ? "" : source + ": ";
}

/// Reads `key` as an array whose items all pass `is_item`; absent keeps `out`.
template <class T>
void get_array(JsonFields& fields, const char* key, std::vector<T>& out,
               bool (Json::*is_item)() const noexcept, const char* expected) {
  if (!fields.has(key)) return;
  const Json& v = fields.raw(key);
  const bool ok = v.is_array() && std::all_of(v.begin(), v.end(),
                                              [&](const Json& item) { return (item.*is_item)(); });
  if (!ok) config_value_error(fields.source(), fields.path_of(key), expected, describe(v));
  out = v.get<std::vector<T>>();
}

}  // namespace

JsonFields::JsonFields(const Json& object, std::string where, std::string source)
    : object_(object), where_(std::move(where)), source_(std::move(source)) {
  if (object_.is_null()) object_ = Json::object();
  if (!object_.is_object()) {
    throw Error(prefix(source_) + (where_.empty() ? "config" : where_) +
                ": expected a JSON object, found " + describe(object_));
  }
}

std::string JsonFields::path_of(const char* key) const {
  return where_.empty() ? std::string(key) : where_ + "." + key;
}

const Json* JsonFields::find(const char* key) {
  known_.insert(key);
  auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

void JsonFields::type_error(const char* key, const char* expected) const {
  config_value_error(source_, path_of(key), expected, describe(object_.at(key)));
}

void JsonFields::get(const char* key, bool& out) {
  if (const Json* v = find(key)) {
    if (!v->is_boolean()) type_error(key, "true or false");
    out = v->get<bool>();
  }
}

void JsonFields::get(const char* key, int& out) {
  int64_t wide = out;
  get(key, wide);
  if (wide < INT32_MIN || wide > INT32_MAX) type_error(key, "a 32-bit integer");
  out = static_cast<int>(wide);
}

void JsonFields::get(const char* key, int64_t& out) {
  if (const Json* v = find(key)) {
    if (!v->is_number_integer()) type_error(key, "an integer");
    out = v->get<int64_t>();
  }
}

void JsonFields::get(const char* key, uint64_t& out) {
  if (const Json* v = find(key)) {
    // A value built in code is a signed integer even when non-negative; files give unsigned.
    const bool non_negative =
        v->is_number_unsigned() || (v->is_number_integer() && v->get<int64_t>() >= 0);
    if (!non_negative) type_error(key, "a non-negative integer");
    out = v->get<uint64_t>();
  }
}

void JsonFields::get(const char* key, double& out) {
  if (const Json* v = find(key)) {
    if (!v->is_number()) type_error(key, "a number");
    out = v->get<double>();
  }
}

void JsonFields::get(const char* key, std::string& out) {
  if (const Json* v = find(key)) {
    if (!v->is_string()) type_error(key, "a string");
    out = v->get<std::string>();
  }
}

void JsonFields::get(const char* key, std::vector<double>& out) {
  get_array(*this, key, out, &Json::is_number, "an array of numbers");
}

void JsonFields::get(const char* key, std::vector<float>& out) {
  get_array(*this, key, out, &Json::is_number, "an array of numbers");
}

void JsonFields::get(const char* key, std::vector<int64_t>& out) {
  get_array(*this, key, out, &Json::is_number_integer, "an array of integers");
}

void JsonFields::get(const char* key, std::vector<std::string>& out) {
  get_array(*this, key, out, &Json::is_string, "an array of strings");
}

void JsonFields::get(const char* key, std::map<std::string, double>& out) {
  if (const Json* v = find(key)) {
    const bool numbers = v->is_object() && std::all_of(v->begin(), v->end(),
                                                       [](const Json& x) { return x.is_number(); });
    if (!numbers) type_error(key, "an object of numbers");
    out = v->get<std::map<std::string, double>>();
  }
}

void JsonFields::get(const char* key, std::map<std::string, std::string>& out) {
  if (const Json* v = find(key)) {
    const bool strings = v->is_object() && std::all_of(v->begin(), v->end(),
                                                       [](const Json& x) { return x.is_string(); });
    if (!strings) type_error(key, "an object of strings");
    out = v->get<std::map<std::string, std::string>>();
  }
}

void JsonFields::get(const char* key, std::map<std::string, std::vector<int64_t>>& out) {
  if (const Json* v = find(key)) {
    const auto is_shape = [](const Json& x) {
      return x.is_array() &&
             std::all_of(x.begin(), x.end(), [](const Json& d) { return d.is_number_integer(); });
    };
    if (!v->is_object() || !std::all_of(v->begin(), v->end(), is_shape)) {
      type_error(key, "an object of integer arrays (name -> shape)");
    }
    out = v->get<std::map<std::string, std::vector<int64_t>>>();
  }
}

JsonFields JsonFields::object(const char* key) {
  const Json* v = find(key);
  return JsonFields(v ? *v : Json::object(), path_of(key), source_);
}

bool JsonFields::has(const char* key) {
  return find(key) != nullptr;
}

const Json& JsonFields::raw(const char* key) {
  static const Json null_value;
  const Json* v = find(key);
  return v ? *v : null_value;
}

void JsonFields::finish() const {
  const std::vector<std::string> known(known_.begin(), known_.end());
  for (auto it = object_.begin(); it != object_.end(); ++it) {
    if (known_.count(it.key())) continue;
    throw Error(prefix(source_) + "unknown key '" + path_of(it.key().c_str()) + "'" +
                did_you_mean(it.key(), known) + "; known keys here: " + join(known));
  }
}

std::string expected_names(const std::vector<std::string>& names) {
  std::vector<std::string> quoted;
  for (const auto& name : names) quoted.push_back("\"" + name + "\"");
  if (quoted.size() == 2) return quoted[0] + " or " + quoted[1];
  return "one of " + join(quoted);
}

void config_value_error(const std::string& source, const std::string& path,
                        const std::string& expected, const std::string& found) {
  throw Error(prefix(source) + path + ": expected " + expected + ", found " + found);
}

Json load_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return Json::parse(buffer.str());
  } catch (const Json::parse_error& e) {
    throw Error(path + ": invalid JSON: " + e.what());
  } catch (const Json::out_of_range& e) {
    // A number past double's range (1E6968) is valid JSON syntax that nlohmann refuses.
    throw Error(path + ": invalid JSON: " + e.what());
  }
}

void apply_override(Json& config, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw OptionError("overrides", "expected key.path=value", assignment);
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::parse_error&) {
    value = text;
  } catch (const Json::out_of_range&) {
    throw OptionError("overrides", "expected a number a double can hold, found '" + text + "'",
                      assignment);
  }
  Json* node = &config;
  const auto parts = split(key, '.');
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) throw OptionError("overrides", "empty key component", assignment);
    if (!node->is_object()) {
      throw OptionError("overrides",
                        "'" + join({parts.begin(), parts.begin() + i}, ".") + "' is not an object",
                        assignment);
    }
    if (i + 1 == parts.size()) {
      (*node)[parts[i]] = value;
    } else {
      node = &(*node)[parts[i]];
      if (node->is_null()) *node = Json::object();
    }
  }
}

void apply_overrides(Json& config, const std::vector<std::string>& assignments) {
  for (const auto& a : assignments) apply_override(config, a);
}

Json load_config(const std::string& path, const std::vector<std::string>& overrides) {
  Json config = path.empty() ? Json::object() : load_json_file(config_file_path(path));
  if (!config.is_object()) throw Error(path + ": expected a JSON object at the top level");
  apply_overrides(config, overrides);
  return config;
}

void ComputeConfig::validate(const std::string& source) const {
  if (threads < 0 || threads > kMaxThreads) {
    config_value_error(source, "compute.threads",
                       "in [0, " + std::to_string(kMaxThreads) + "] (0 = every core)",
                       std::to_string(threads));
  }
  if (device != "cpu" && device != "cuda" && device != "auto") {
    config_value_error(source, "compute.device", "one of cpu, cuda, auto", "'" + device + "'");
  }
}

}  // namespace craft
