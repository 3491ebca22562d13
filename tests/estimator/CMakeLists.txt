craft_add_test(test_online_filter SOURCES test_online_filter.cpp LABELS unit)
