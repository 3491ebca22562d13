#include "cli.h"

namespace craft::cli {

void register_demo(CLI::App& root, CommandTable& table) {
  add_not_implemented(root, table, "demo", "Run the whole pipeline end to end on the simulator");
}

}  // namespace craft::cli
