# craft_add_test(<name> SOURCES ... LABELS unit|slow|sim|python [TIMEOUT s] [COST s])
craft_add_test(test_plot SOURCES test_plot.cpp LABELS unit)
target_link_libraries(test_plot PRIVATE craft_opencv)
