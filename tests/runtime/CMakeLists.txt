craft_add_test(test_runtime SOURCES test_bundle.cpp test_mode_switch.cpp test_recovery.cpp LABELS unit)
craft_add_test(test_runtime_bundle SOURCES test_runtime_bundle.cpp LABELS slow)
craft_add_test(test_policy_bundle SOURCES test_policy_bundle.cpp LABELS slow sim)
