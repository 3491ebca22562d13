# Debian's python3, where the reference packages (numpy, scipy, pywt, torch) live.
set(CRAFT_TEST_PYTHON /usr/bin/python3)

# Helpers shared by every test executable (tests/test_util.h).
add_library(craft_test_util STATIC test_util.cpp)
target_link_libraries(craft_test_util PUBLIC craft)
target_include_directories(craft_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(craft_test_util PUBLIC CRAFT_CLI_PATH="$<TARGET_FILE:craft_cli>"
                                                  CRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  CRAFT_VERSION="${PROJECT_VERSION}"
                                                  CRAFT_TEST_PYTHON="${CRAFT_TEST_PYTHON}")
add_dependencies(craft_test_util craft_cli)
craft_set_warnings(craft_test_util)
add_library(craft_test_main STATIC test_main.cpp)
target_link_libraries(craft_test_main PUBLIC craft GTest::gtest)
craft_set_warnings(craft_test_main)

# One folder per module, in layer order (docs/architecture.md), plus the architecture's own
# checks, the shipped configs' and the scripts'.
add_subdirectory(architecture)
add_subdirectory(configs)
add_subdirectory(core)
add_subdirectory(domain)
add_subdirectory(recorder)
add_subdirectory(signals)
add_subdirectory(models)
add_subdirectory(estimator)
add_subdirectory(policy)
add_subdirectory(runtime)
add_subdirectory(datasets)
add_subdirectory(distributed)
add_subdirectory(train)
add_subdirectory(sim)
add_subdirectory(export)
add_subdirectory(viz)
add_subdirectory(rollout)
add_subdirectory(demo)
add_subdirectory(apps)
add_subdirectory(scripts)
add_subdirectory(fuzz)
if(CRAFT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
