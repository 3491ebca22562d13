#pragma once
// Internal to src/signals: refusals that name the setting and its value.

#include <cstdio>
#include <string>

#include "core/config.h"

namespace craft::signals::detail {

/// Shortest round-trip-ish rendering of a setting's value ("150", "0.256").
inline std::string num(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

/// Error "<what>: <setting>: expected <expected>, found <value>".
[[noreturn]] inline void refuse(const std::string& what, const std::string& setting,
                                const std::string& expected, double value) {
  config_value_error(what, setting, expected, num(value));
}

}  // namespace craft::signals::detail
