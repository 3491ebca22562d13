#include "cli.h"
namespace craft::cli {
void register_eval(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "eval", "eval"); }
}  // namespace craft::cli
