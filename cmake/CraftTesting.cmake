# craft_add_test(<name> SOURCES <files...> LABELS <unit|slow|sim|python...> [TIMEOUT s] [COST s])
# Builds one GoogleTest executable and registers it with CTest, labelled, so that `ctest -L unit`
# picks the fast tier and `ctest -LE slow` leaves the slow one out. By default the executable is
# one CTest test: its suites' shared set-ups (a trained estimator, a bundle) run once, and the
# process starts once instead of once per case (libtorch takes about a second to load).
# -DCRAFT_TEST_PER_CASE=ON registers every case on its own instead (`ctest -R Suite.Case`).
# COST, the seconds the executable takes, lets CTest start the long ones first on a fresh build
# that has no timing record yet.
option(CRAFT_TEST_PER_CASE "Register each GoogleTest case as its own CTest test" OFF)
# Every test's environment: idle OpenMP threads sleep instead of spinning. `ctest -j` runs
# several programs that each start craft on every core (--threads), and threads spinning in one
# take the cores from the others (about 6 % of the suite's time on 2 cores).
set(CRAFT_TEST_ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

function(craft_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT;COST" "SOURCES;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  if(NOT ARG_COST)
    set(ARG_COST 1)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE craft_test_util craft_test_main craft GTest::gtest)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  add_dependencies(${name} craft_cli)
  craft_set_warnings(${name})
  craft_compile_sources(${name})
  set(environment ${CRAFT_TEST_ENVIRONMENT} OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1)
  if(CRAFT_TEST_PER_CASE)
    # gtest_discover_tests forwards PROPERTIES as key/value pairs: a list travels escaped.
    string(REPLACE ";" "\\;" labels "${ARG_LABELS}")
    string(REPLACE ";" "\\;" environment "${environment}")
    gtest_discover_tests(${name}
      DISCOVERY_MODE PRE_TEST
      DISCOVERY_TIMEOUT 120
      PROPERTIES LABELS "${labels}" TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "${environment}")
  else()
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
                                            COST ${ARG_COST} ENVIRONMENT "${environment}")
  endif()
endfunction()
