craft_add_test(test_demo SOURCES test_demo.cpp LABELS slow sim TIMEOUT 1200 COST 40)
