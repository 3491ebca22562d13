#include "cli.h"
namespace craft::cli {
void register_transform(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "transform", "transform"); }
}  // namespace craft::cli
