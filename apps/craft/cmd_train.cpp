#include "cli.h"
namespace craft::cli {
void register_train(CLI::App& root, CommandTable& table) { add_not_implemented(root, table, "train", "train"); }
}  // namespace craft::cli
