craft_add_test(test_runtime SOURCES test_bundle.cpp test_mode_switch.cpp test_recovery.cpp
               test_runtime_options.cpp test_safety.cpp LABELS unit)
craft_add_test(test_runtime_bundle SOURCES test_runtime_bundle.cpp LABELS slow COST 11)
craft_add_test(test_policy_bundle SOURCES test_policy_bundle.cpp LABELS slow sim COST 74)
# The robot-side example app, run on this test's bundle.
target_compile_definitions(test_policy_bundle
                           PRIVATE CRAFT_REPLAY_PATH="$<TARGET_FILE:craft_runtime_replay>")
add_dependencies(test_policy_bundle craft_runtime_replay)
# A robot program in miniature: craft/runtime.h and craft_runtime, nothing else. Alone it checks
# the refusal of a missing bundle; test_runtime_bundle steps its bundle with it.
add_executable(runtime_only runtime_only.cpp)
target_link_libraries(runtime_only PRIVATE craft_runtime)
craft_set_warnings(runtime_only)
add_test(NAME runtime.runtime_only COMMAND runtime_only)
set_tests_properties(runtime.runtime_only PROPERTIES LABELS unit TIMEOUT 60)
target_compile_definitions(test_runtime_bundle
                           PRIVATE CRAFT_RUNTIME_ONLY_PATH="$<TARGET_FILE:runtime_only>")
add_dependencies(test_runtime_bundle runtime_only)
craft_add_test(test_sensor_health SOURCES test_sensor_health.cpp LABELS unit)
