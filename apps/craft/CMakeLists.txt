add_executable(craft_cli
  main.cpp
  cli.cpp
  cmd_chart.cpp
  cmd_demo.cpp
  cmd_eval.cpp
  cmd_export.cpp
  cmd_generate.cpp
  cmd_info.cpp
  cmd_inspect.cpp
  cmd_label.cpp
  cmd_recovery.cpp
  cmd_rollout.cpp
  cmd_signal.cpp
  cmd_sweep.cpp
  cmd_train.cpp
  cmd_transform.cpp)
set_target_properties(craft_cli PROPERTIES OUTPUT_NAME craft)
target_link_libraries(craft_cli PRIVATE craft CLI11::CLI11)
target_compile_definitions(craft_cli PRIVATE CRAFT_VERSION="${PROJECT_VERSION}")
craft_set_warnings(craft_cli)
craft_compile_sources(craft_cli)
# One translation unit: the commands spend most of their compile time on the same CLI11 and
# nlohmann-json code (14 files took 170 s of CPU, one takes 21 s).
set_target_properties(craft_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
