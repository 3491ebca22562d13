craft_add_test(test_cli SOURCES test_cli.cpp LABELS unit)
craft_add_test(test_demo SOURCES test_demo.cpp LABELS slow sim TIMEOUT 1200)
