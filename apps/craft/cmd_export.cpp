#include "cli.h"
namespace craft::cli {
void register_export(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "export", "export"); }
}  // namespace craft::cli
