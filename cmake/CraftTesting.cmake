# craft_add_test(<name> SOURCES <files...> LABELS <unit|slow|sim|python...>)
# Builds one GoogleTest executable and registers each of its tests with CTest, labelled, so that
# `ctest -L unit` picks the fast tier and `ctest -LE slow` leaves the slow one out.
function(craft_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE craft_test_util craft GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    CRAFT_CLI_PATH="$<TARGET_FILE:craft_cli>"
    CRAFT_TEST_PYTHON="/usr/bin/python3")
  add_dependencies(${name} craft_cli)
  craft_set_warnings(${name})
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
               ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1")
endfunction()
