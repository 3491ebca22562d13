#include "cli.h"
namespace craft::cli {
void register_sweep(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "sweep", "sweep"); }
}  // namespace craft::cli
