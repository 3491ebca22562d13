# Utilities with no domain in them: errors, files, config parsing, text, .npy, progress,
# statistics, threads and the compute settings.
craft_module(core
  PUBLIC_LIBS craft_torch nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_LIBS ${CMAKE_DL_LIBS})
# The source tree's data folders are the last place a program looks (core/fs.h data_path).
target_compile_definitions(craft_core PRIVATE CRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
