craft_add_test(test_episode SOURCES test_episode.cpp LABELS unit)
craft_add_test(test_episode_python SOURCES test_episode_python.cpp LABELS python)
craft_add_test(test_policy_dataset SOURCES test_policy_dataset.cpp LABELS unit)
craft_add_test(test_labels SOURCES test_labels.cpp LABELS unit)
