# craft_add_test(<name> SOURCES ... LABELS unit|slow|sim|python)
craft_add_test(test_act SOURCES test_act.cpp LABELS unit)
craft_add_test(test_act_python SOURCES test_act_python.cpp LABELS python)
craft_add_test(test_policy_data SOURCES test_policy_data.cpp LABELS unit)
