#pragma once
// Error tiers (after Drake's): user input and I/O throw these; invariants use CRAFT_DEMAND.
// The CLI maps them to exit codes: Error -> 1, UsageError and NotImplementedError -> 2.

#include <stdexcept>
#include <string>

namespace craft {

/// Bad input or a failed operation: the message names the file, the field, what was expected
/// and what was found.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A command line that cannot be acted on (unknown flag, bad value, missing argument).
class UsageError : public Error {
 public:
  using Error::Error;
};

/// A bad value of one option of a library entry point: a field of its Options struct. The
/// message reads "<field>: <problem>", or "<field> <entry>: <problem>" when one entry of a list
/// field is at fault; a front end that spells the option otherwise names its own spelling
/// instead (the CLI its flag: `rollouts` is reported as `--rollouts`, `overrides` as `--set`).
class OptionError : public UsageError {
 public:
  OptionError(const std::string& field, const std::string& problem, const std::string& entry = "")
      : UsageError(field + (entry.empty() ? "" : " " + entry) + ": " + problem),
        field_(field),
        problem_(problem),
        entry_(entry) {}
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }
  /// The list entry at fault ("a.b=1" of overrides), "" for the field as a whole.
  const std::string& entry() const { return entry_; }

 private:
  std::string field_;
  std::string problem_;
  std::string entry_;
};

/// A feature that is not built yet. It says so instead of printing fake output.
class NotImplementedError : public Error {
 public:
  explicit NotImplementedError(const std::string& what) : Error(what + ": not implemented yet") {}
};

[[noreturn]] void demand_failed(const char* condition, const char* file, int line,
                                const std::string& message);

}  // namespace craft

/// Always-on invariant check for programming errors (never for user input).
#define CRAFT_DEMAND(condition, message)                                               \
  do {                                                                                 \
    if (!(condition)) ::craft::demand_failed(#condition, __FILE__, __LINE__, message); \
  } while (0)
