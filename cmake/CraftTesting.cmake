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
  target_link_libraries(${name} PRIVATE craft_test_util craft_test_main craft GTest::gtest)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  add_dependencies(${name} craft_cli)
  craft_set_warnings(${name})
  # PROPERTIES takes key/value pairs: a label list must travel as one escaped value.
  string(REPLACE ";" "\\;" labels "${ARG_LABELS}")
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS "${labels}" TIMEOUT ${ARG_TIMEOUT}
               ENVIRONMENT "OMP_NUM_THREADS=1\\;OPENBLAS_NUM_THREADS=1")
endfunction()
