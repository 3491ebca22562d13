#include "cli.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "core/compute.h"
#include "core/error.h"

namespace craft::cli {

CLI::App* CommandTable::add(CLI::App* app, CommandRun run) {
  commands_.emplace_back(app, std::move(run));
  return app;
}

CLI::App* CommandTable::find(const std::string& name) const {
  for (const auto& [app, run] : commands_) {
    if (app->get_name() == name) return app;
  }
  return nullptr;
}

void CommandTable::alias(CLI::App* app, const std::string& field, const std::string& flag) {
  aliases_[app][field] = flag;
}

std::string CommandTable::flag_for(const CLI::App& app, const std::string& field) const {
  const auto names = aliases_.find(&app);
  if (names != aliases_.end()) {
    const auto it = names->second.find(field);
    if (it != names->second.end()) return it->second;
  }
  // Every command spells its list of config overrides --set.
  if (field == "overrides") return app.get_option_no_throw("--set") ? "--set" : "";
  std::string stem = field;
  for (const char* suffix : {"_dir", "_s", "_ms", "_hz"}) {
    const std::string s = suffix;
    if (stem.size() > s.size() && stem.compare(stem.size() - s.size(), s.size(), s) == 0) {
      stem.resize(stem.size() - s.size());
      break;
    }
  }
  for (std::string name : {field, stem}) {
    std::replace(name.begin(), name.end(), '_', '-');
    if (app.get_option_no_throw("--" + name) != nullptr) return "--" + name;
  }
  return "";
}

int CommandTable::run_parsed() const {
  for (const auto& [app, run] : commands_) {
    if (!app->parsed()) continue;
    try {
      return run();
    } catch (const OptionError& e) {
      // The library names its option field; the user typed the flag.
      const std::string flag = flag_for(*app, e.field());
      if (flag.empty()) throw;
      throw UsageError(e.message_as(flag));
    } catch (const OptionFailure& e) {
      const std::string flag = flag_for(*app, e.field());
      if (flag.empty()) throw;
      throw Error(e.message_as(flag));
    }
  }
  return 2;
}

void add_not_implemented(CLI::App& root, CommandTable& table, const std::string& name,
                         const std::string& description) {
  CLI::App* app = root.add_subcommand(name, description + " (not implemented yet)");
  app->allow_extras();
  table.add(app, [name]() -> int { throw NotImplementedError("craft " + name); });
}

namespace {

std::string command_word(int argc, char** argv, const CommandTable& table) {
  for (int i = 1; i < argc; ++i) {
    if (table.find(argv[i])) return argv[i];
  }
  return "";
}

/// A required option has no default to show ("--fs FLOAT REQUIRED", not "FLOAT=1000").
void hide_required_defaults(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    if (option->get_required()) option->default_str("");
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    hide_required_defaults(*sub);
  }
}

std::string prefix_for(const std::string& command) {
  return command.empty() ? "craft" : "craft " + command;
}

}  // namespace

int run(int argc, char** argv) {
  CLI::App root(
      "CRAFT: mechanoreceptor-inspired tactile perception for contact-rich bimanual "
      "manipulation. Train, evaluate and export tactile affordance estimators and "
      "CACT policies; simulate the unscrewing task.",
      "craft");
  root.option_defaults()->always_capture_default();
  root.require_subcommand(1);
  // The global flags work after the command too: a subcommand passes what it does not know up.
  root.fallthrough();
  root.set_version_flag("--version", CRAFT_VERSION);
  CommandTable table;
  table.globals().argv.assign(argv, argv + argc);
  root.add_option("--threads", table.globals().threads,
                  "libtorch intra-op threads (0 = $CRAFT_NUM_THREADS or every core)")
      ->check(CLI::NonNegativeNumber);
  root.add_flag("-q,--quiet", table.globals().quiet, "no progress output");

  register_generate(root, table);
  register_inspect(root, table);
  register_label(root, table);
  register_transform(root, table);
  register_signal(root, table);
  register_train(root, table);
  register_eval(root, table);
  register_sweep(root, table);
  register_info(root, table);
  register_export(root, table);
  register_recovery(root, table);
  register_rollout(root, table);
  register_chart(root, table);
  register_demo(root, table);

  hide_required_defaults(root);
  const std::string command = command_word(argc, argv, table);
  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s\nRun '%s --help' for the flags and their defaults.\n",
                 prefix_for(command).c_str(), e.what(), prefix_for(command).c_str());
    return 2;
  }

  try {
    const std::string warning = blas_warning(detect_blas());
    if (!warning.empty()) std::fprintf(stderr, "%s\n", warning.c_str());
    configure_threads(table.globals().threads);
    configure_allocator();
    return table.run_parsed();
  } catch (const NotImplementedError& e) {
    std::fprintf(stderr, "%s: error: %s\n", prefix_for(command).c_str(), e.what());
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: error: %s\n", prefix_for(command).c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", prefix_for(command).c_str(), e.what());
    return 1;
  }
}

}  // namespace craft::cli
