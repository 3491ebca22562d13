craft_add_test(test_closed_loop SOURCES test_closed_loop.cpp LABELS slow sim TIMEOUT 900)
craft_add_test(test_success_chart SOURCES test_success_chart.cpp LABELS unit)
