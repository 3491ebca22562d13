#include "cli.h"
namespace craft::cli {
void register_generate(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "generate", "generate"); }
}  // namespace craft::cli
