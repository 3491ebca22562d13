craft_add_test(test_runtime SOURCES test_bundle.cpp test_mode_switch.cpp test_recovery.cpp LABELS unit)
craft_add_test(test_runtime_bundle SOURCES test_runtime_bundle.cpp LABELS slow)
craft_add_test(test_policy_bundle SOURCES test_policy_bundle.cpp LABELS slow sim)
# The robot-side example app, run on this test's bundle.
target_compile_definitions(test_policy_bundle
                           PRIVATE CRAFT_REPLAY_PATH="$<TARGET_FILE:craft_runtime_replay>")
add_dependencies(test_policy_bundle craft_runtime_replay)
