// craft info: the toolkit's build and compute environment, and (with --config) model sizes.

#include <iostream>

#include "cli.h"
#include "core/compute.h"
#include "core/config.h"
#include "core/error.h"
#include "core/torch_info.h"

namespace craft::cli {

void register_info(CLI::App& root, CommandTable& table) {
  auto config_path = std::make_shared<std::string>();
  CLI::App* app = root.add_subcommand(
      "info", "Print the environment (BLAS, threads, device) or a model config's parameters");
  app->add_option("--config", *config_path, "a model config: print its parameter counts");
  table.add(app, [config_path]() {
    if (!config_path->empty()) throw NotImplementedError("craft info --config");
    const BlasInfo blas = detect_blas();
    Json info = {{"craft_version", CRAFT_VERSION},
                 {"torch_version", torch_version()},
                 {"blas", {{"name", blas.name}, {"library", blas.library_path},
                           {"reference", blas.reference}}},
                 {"intra_op_threads", torch_num_threads()},
                 {"hardware_threads", hardware_threads()},
                 {"cuda_available", cuda_available()},
                 {"default_device", resolve_device("auto")}};
    std::cout << info.dump(2) << "\n";
    return 0;
  });
}

}  // namespace craft::cli
