#pragma once
// Internal to src/signals: refusals that name the setting and its value.

#include <cmath>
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

/// How a caller's messages name a band: its two settings and what an edge is called.
struct BandNames {
  const char* low;   ///< "low_hz"
  const char* high;  ///< "high_hz"
  const char* edge;  ///< "a band edge"
};

/// Refuses unless fs_hz is a positive rate and 0 < low_hz < high_hz < fs_hz / 2.
inline void check_band(const std::string& what, double fs_hz, double low_hz, double high_hz,
                       const BandNames& names) {
  const std::string edge = names.edge;
  if (!(fs_hz > 0) || !std::isfinite(fs_hz)) refuse(what, "fs_hz", "a positive rate", fs_hz);
  if (!(low_hz > 0)) refuse(what, names.low, edge + " > 0 Hz", low_hz);
  if (!(low_hz < high_hz)) {
    refuse(what, names.low, edge + " below " + names.high + "=" + num(high_hz) + " Hz", low_hz);
  }
  if (!(high_hz < fs_hz / 2)) {
    refuse(what, names.high,
           edge + " below Nyquist (fs/2 = " + num(fs_hz / 2) + " Hz at fs_hz=" + num(fs_hz) + ")",
           high_hz);
  }
}

}  // namespace craft::signals::detail
