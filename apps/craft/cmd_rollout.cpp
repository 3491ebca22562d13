#include "cli.h"
namespace craft::cli {
void register_rollout(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "rollout", "rollout"); }
}  // namespace craft::cli
