# craft_add_test(<name> SOURCES ... LABELS unit|slow|sim|python [TIMEOUT s] [COST s])
craft_add_test(test_act SOURCES test_act.cpp LABELS unit COST 30)
craft_add_test(test_act_python SOURCES test_act_python.cpp LABELS python COST 14)
craft_add_test(test_state_dict SOURCES test_state_dict.cpp LABELS unit COST 2)
