craft_add_test(test_online_filter SOURCES test_online_filter.cpp LABELS unit)
craft_add_test(test_perception SOURCES test_perception.cpp LABELS unit)
