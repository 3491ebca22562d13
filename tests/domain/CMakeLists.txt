craft_add_test(test_domain SOURCES test_episode_checks.cpp test_tactile_geometry.cpp LABELS unit)
