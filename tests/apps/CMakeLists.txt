craft_add_test(test_cli SOURCES test_cli.cpp LABELS unit)
