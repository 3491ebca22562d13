# craft_add_test(<name> SOURCES ... LABELS unit|slow|sim|python)
craft_add_test(test_train_basics SOURCES test_split_metrics.cpp test_online_filter.cpp LABELS unit)
craft_add_test(test_train_torch SOURCES test_train_torch.cpp LABELS unit)
craft_add_test(test_estimator_cli SOURCES test_estimator_cli.cpp LABELS slow)
