# Helpers shared by every test executable (tests/test_util.h).
add_library(craft_test_util STATIC test_util.cpp)
target_link_libraries(craft_test_util PUBLIC craft)
target_include_directories(craft_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(craft_test_util PUBLIC CRAFT_CLI_PATH="$<TARGET_FILE:craft_cli>"
                                                  CRAFT_TEST_PYTHON="/usr/bin/python3")
add_dependencies(craft_test_util craft_cli)
craft_set_warnings(craft_test_util)

add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(apps)
add_subdirectory(signals)
add_subdirectory(sim)
add_subdirectory(models)
add_subdirectory(train)
add_subdirectory(runtime)
add_subdirectory(rollout)
