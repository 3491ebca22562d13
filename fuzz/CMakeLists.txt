# The libFuzzer harnesses (docs/fuzzing.md), one program each in bin/, built with -DCRAFT_FUZZ=ON
# (clang). The same harness functions, without libFuzzer, replay the seed corpora of
# fuzz/corpus/ and the crash inputs of tests/fuzz_regressions/ in the normal test suite
# (tests/fuzz).
include(${CMAKE_CURRENT_SOURCE_DIR}/harnesses.cmake)
add_library(craft_fuzz_util STATIC fuzz_util.cpp)
target_link_libraries(craft_fuzz_util PUBLIC craft)
craft_set_warnings(craft_fuzz_util)
craft_compile_sources(craft_fuzz_util)
foreach(harness IN LISTS CRAFT_FUZZ_HARNESSES)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE craft_fuzz_util craft)
  target_compile_definitions(${harness} PRIVATE CRAFT_FUZZ_LIBFUZZER ${CRAFT_FUZZ_DEFINITIONS})
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
  craft_set_warnings(${harness})
  craft_compile_sources(${harness})
endforeach()
