add_executable(craft_bench
  bench_main.cpp
  bench_estimator.cpp
  bench_signals.cpp
  bench_sim.cpp
  bench_models.cpp
  bench_runtime.cpp
  bench_distributed.cpp)
target_link_libraries(craft_bench PRIVATE craft benchmark::benchmark)
craft_set_warnings(craft_bench)
craft_compile_sources(craft_bench)
target_compile_definitions(craft_bench PRIVATE CRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The recorder under a robot's streams, paced in real time or faster (docs/benchmarks.md).
add_executable(craft_record_load record_load.cpp)
target_link_libraries(craft_record_load PRIVATE craft_recorder craft_core)
craft_set_warnings(craft_record_load)
