# Every seed of fuzz/corpus/<harness>/ and every crash input kept in tests/fuzz_regressions/
# <harness>/ through its harness, built here as plain functions (no libFuzzer, any compiler).
include(${PROJECT_SOURCE_DIR}/fuzz/harnesses.cmake)
set(harness_sources ${PROJECT_SOURCE_DIR}/fuzz/fuzz_util.cpp)
foreach(harness IN LISTS CRAFT_FUZZ_HARNESSES)
  list(APPEND harness_sources ${PROJECT_SOURCE_DIR}/fuzz/${harness}.cpp)
endforeach()
craft_add_test(test_fuzz_replay SOURCES test_fuzz_replay.cpp ${harness_sources} LABELS unit COST 20)
target_include_directories(test_fuzz_replay PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(test_fuzz_replay PRIVATE ${CRAFT_FUZZ_DEFINITIONS})
# Under the sanitizers the kept inputs meet libtorch's own leak on malformed zips, which the fuzz
# smoke suppresses too (fuzz/lsan.supp says why); elsewhere LSAN_OPTIONS is unread.
set_property(TEST test_fuzz_replay APPEND PROPERTY ENVIRONMENT
             "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/fuzz/lsan.supp:print_suppressions=0")
