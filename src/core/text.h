#pragma once
// Small string helpers shared by config parsing, the CLI and error messages.

#include <string>
#include <string_view>
#include <vector>

namespace craft {

/// Levenshtein distance, used to suggest the closest known key or value.
int edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `key`, or "" when none is reasonably close.
std::string closest_match(std::string_view key, const std::vector<std::string>& candidates);

/// " (did you mean 'x'?)" or "".
std::string did_you_mean(std::string_view key, const std::vector<std::string>& candidates);

std::vector<std::string> split(std::string_view text, char separator);

/// "a, b, c".
std::string join(const std::vector<std::string>& items, std::string_view separator = ", ");

/// Human-readable duration: "850 ms", "12.3 s", "4 min 05 s", "1 h 02 min".
std::string format_duration(double seconds);

/// A number as a message shows it: the shortest of "%g" style, "0.02", "1e+06", "nan".
std::string number_text(double value);

/// A fraction as every summary line shows it: 0.9512 -> "95.1%", NaN -> "n/a".
std::string percent_text(double fraction);

}  // namespace craft
