# craft_add_test(<name> SOURCES ... LABELS unit|slow|sim|python [TIMEOUT s] [COST s])
craft_add_test(test_train_basics SOURCES test_split_metrics.cpp test_sweep_config.cpp
               test_train_config.cpp LABELS unit)
craft_add_test(test_policy_run SOURCES test_policy_run.cpp LABELS unit COST 41)
craft_add_test(test_train_torch SOURCES test_train_torch.cpp LABELS unit)
craft_add_test(test_estimator_cli SOURCES test_estimator_cli.cpp LABELS slow COST 40)
# Other skins end to end: trained, exported, then replayed through the robot runtime.
target_compile_definitions(test_estimator_cli
                           PRIVATE CRAFT_REPLAY_PATH="$<TARGET_FILE:craft_runtime_replay>")
add_dependencies(test_estimator_cli craft_runtime_replay)
craft_add_test(test_checkpoint_faults SOURCES test_checkpoint_faults.cpp LABELS slow COST 30)
