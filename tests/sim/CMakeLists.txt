# Simulator tests: the fast parts (config, driver, tactile, scene, recovery) and whole episodes.
craft_add_test(test_sim_unit SOURCES test_sim_unit.cpp LABELS unit sim)
craft_add_test(test_sim_episode SOURCES test_sim_episode.cpp LABELS sim slow COST 62)
