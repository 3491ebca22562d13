craft_add_test(test_act_policy SOURCES test_act_policy.cpp LABELS unit COST 10)
