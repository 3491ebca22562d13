#pragma once
// Error tiers (after Drake's): user input and I/O throw these; invariants use CRAFT_DEMAND.
// The CLI maps them to exit codes: Error -> 1, UsageError and NotImplementedError -> 2.

#include <stdexcept>
#include <string>
#include <utility>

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

/// What an option's error is about: a field of an entry point's Options struct, the problem,
/// and the list entry at fault ("a.b=1" of overrides), "" for the field as a whole. It reads
/// "<field>: <problem>" or "<field> <entry>: <problem>"; a front end that spells the option
/// otherwise names its own spelling instead (the CLI its flag: `rollouts` is `--rollouts`,
/// `overrides` is `--set`).
class OptionProblem {
 public:
  OptionProblem(std::string field, std::string problem, std::string entry)
      : field_(std::move(field)), problem_(std::move(problem)), entry_(std::move(entry)) {}
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }
  const std::string& entry() const { return entry_; }
  /// The message with `name` for the field.
  std::string message_as(const std::string& name) const {
    return name + (entry_.empty() ? "" : " " + entry_) + ": " + problem_;
  }

 private:
  std::string field_;
  std::string problem_;
  std::string entry_;
};

/// A bad value of one option (a usage error).
class OptionError : public UsageError, public OptionProblem {
 public:
  OptionError(const std::string& field, const std::string& problem, const std::string& entry = "")
      : UsageError(OptionProblem(field, problem, entry).message_as(field)),
        OptionProblem(field, problem, entry) {}
};

/// A well-formed option whose target cannot be used: an output folder that holds files, a run
/// folder without the files a resume needs (a failure, not a usage error).
class OptionFailure : public Error, public OptionProblem {
 public:
  OptionFailure(const std::string& field, const std::string& problem, const std::string& entry = "")
      : Error(OptionProblem(field, problem, entry).message_as(field)),
        OptionProblem(field, problem, entry) {}
};

/// A feature that is not built yet. It says so instead of printing fake output.
class NotImplementedError : public Error {
 public:
  /// "<what>: not implemented yet" (once, when `what` says it already).
  explicit NotImplementedError(const std::string& what) : Error(with_suffix(what)) {}

 private:
  static std::string with_suffix(const std::string& what) {
    const std::string suffix = ": not implemented yet";
    const bool has = what.size() >= suffix.size() &&
                     what.compare(what.size() - suffix.size(), suffix.size(), suffix) == 0;
    return has ? what : what + suffix;
  }
};

[[noreturn]] void demand_failed(const char* condition, const char* file, int line,
                                const std::string& message);

}  // namespace craft

/// Always-on invariant check for programming errors (never for user input).
#define CRAFT_DEMAND(condition, message)                                               \
  do {                                                                                 \
    if (!(condition)) ::craft::demand_failed(#condition, __FILE__, __LINE__, message); \
  } while (0)
