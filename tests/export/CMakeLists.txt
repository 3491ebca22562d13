craft_add_test(test_export_config SOURCES test_export_config.cpp LABELS unit)
