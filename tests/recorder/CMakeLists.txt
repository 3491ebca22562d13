craft_add_test(test_recorder SOURCES test_recorder.cpp LABELS unit)
