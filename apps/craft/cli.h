#pragma once
// The `craft` command line: each subcommand lives in its own cmd_<name>.cpp, parses its
// flags with CLI11 and calls the library. Errors reach main() as exceptions and leave as
// "craft <cmd>: error: <message>" with exit 1 (failure) or 2 (usage, not implemented).

#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace craft::cli {

/// Flags every subcommand shares.
struct GlobalOptions {
  int threads = 0;  ///< libtorch intra-op threads; 0 = CRAFT_NUM_THREADS or every core
  bool quiet = false;
  std::vector<std::string> argv;  ///< the command line as given (a launcher starts copies)
};

using CommandRun = std::function<int()>;

class CommandTable {
 public:
  /// Registers `run` for subcommand `app`; returns `app` for chaining.
  CLI::App* add(CLI::App* app, CommandRun run);
  /// Names `flag` as the spelling of a library option field that flag_for() cannot derive.
  void alias(CLI::App* app, const std::string& field, const std::string& flag);
  /// The flag of `app` that sets the library option `field` (core/error.h OptionError):
  /// an alias, else "--" + the field with '-' for '_', with or without its unit or folder
  /// suffix (reset_delay_s is --reset-delay, out_dir --out), and --set for overrides; "" when
  /// `app` has none.
  std::string flag_for(const CLI::App& app, const std::string& field) const;
  /// The subcommand for a command-line word, or nullptr.
  CLI::App* find(const std::string& name) const;
  /// Runs whichever subcommand was parsed.
  int run_parsed() const;
  const GlobalOptions& globals() const { return globals_; }
  GlobalOptions& globals() { return globals_; }

 private:
  std::vector<std::pair<CLI::App*, CommandRun>> commands_;
  std::map<const CLI::App*, std::map<std::string, std::string>> aliases_;
  GlobalOptions globals_;
};

/// A subcommand that is not built yet: it accepts any flags, says so and exits 2.
void add_not_implemented(CLI::App& root, CommandTable& table, const std::string& name,
                         const std::string& description);

// The subcommands, in the order `craft --help` lists them.
// Data: record demonstrations, check episode files, compute the transforms.
void register_generate(CLI::App& root, CommandTable& table);
void register_inspect(CLI::App& root, CommandTable& table);
void register_label(CLI::App& root, CommandTable& table);
void register_transform(CLI::App& root, CommandTable& table);
void register_signal(CLI::App& root, CommandTable& table);
// Models: train, evaluate, compare over seeds, count parameters.
void register_train(CLI::App& root, CommandTable& table);
void register_eval(CLI::App& root, CommandTable& table);
void register_sweep(CLI::App& root, CommandTable& table);
void register_info(CLI::App& root, CommandTable& table);
// Deployment: bundle for the robot runtime, run it in closed loop, chart the outcome.
void register_export(CLI::App& root, CommandTable& table);
void register_recovery(CLI::App& root, CommandTable& table);
void register_rollout(CLI::App& root, CommandTable& table);
void register_chart(CLI::App& root, CommandTable& table);
// The whole pipeline, small.
void register_demo(CLI::App& root, CommandTable& table);

/// Parses and runs; the whole of main().
int run(int argc, char** argv);

}  // namespace craft::cli
