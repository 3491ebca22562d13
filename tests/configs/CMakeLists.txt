# The configs shipped in configs/ and configs/fig3/: the only tests that read them.
craft_add_test(test_configs SOURCES test_configs.cpp LABELS unit)
craft_add_test(test_configs_python SOURCES test_configs_python.cpp LABELS python)
