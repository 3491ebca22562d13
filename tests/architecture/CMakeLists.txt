# The architecture's rules (docs/architecture.md), checked on every test run: includes go down
# the layer order and match each folder's DEPENDS, the robot library holds no training,
# export, datasets, simulator or HDF5 symbol, and no function is over 100 lines.
# Standard-library Python only.
add_test(NAME architecture.layers
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME architecture.layer_check_fixtures
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_selftest.py)
add_test(NAME architecture.runtime_symbols
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_runtime_symbols.py
                 $<TARGET_FILE:craft_runtime> $<TARGET_FILE:craft_core> $<TARGET_FILE:craft_domain>
                 $<TARGET_FILE:craft_signals> $<TARGET_FILE:craft_models>
                 $<TARGET_FILE:craft_estimator> $<TARGET_FILE:craft_policy>)
# The symbol check's negative control: the training and datasets libraries must fail it.
add_test(NAME architecture.runtime_symbols_catch_training
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_runtime_symbols.py
                 $<TARGET_FILE:craft_train> $<TARGET_FILE:craft_datasets>)
set_tests_properties(architecture.runtime_symbols_catch_training PROPERTIES
                     PASS_REGULAR_EXPRESSION "torch::optim \\(training\\)")
add_test(NAME architecture.function_length
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py
                 ${PROJECT_SOURCE_DIR})
add_test(NAME architecture.function_length_selftest
         COMMAND ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py
                 --selftest)
set_tests_properties(architecture.layers architecture.layer_check_fixtures
                     architecture.function_length architecture.function_length_selftest
                     architecture.runtime_symbols architecture.runtime_symbols_catch_training
                     PROPERTIES LABELS unit TIMEOUT 120)
