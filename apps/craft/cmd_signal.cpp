#include "cli.h"
namespace craft::cli {
void register_signal(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "signal", "signal"); }
}  // namespace craft::cli
