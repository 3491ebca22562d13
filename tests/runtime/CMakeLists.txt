craft_add_test(test_runtime SOURCES test_bundle.cpp test_mode_switch.cpp LABELS unit)
