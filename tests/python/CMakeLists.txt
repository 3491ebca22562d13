# The craft package's tests: pytest (Debian's python3-pytest) on build/python, against the CLI
# and craft_runtime_replay of this build.
set(craft_pytest_env ${CRAFT_TEST_ENVIRONMENT}
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1"
    "CRAFT_CLI=$<TARGET_FILE:craft_cli>"
    "CRAFT_REPLAY=$<TARGET_FILE:craft_runtime_replay>" "CRAFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
set(craft_pytest ${CRAFT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run.py --rootdir
                 ${CMAKE_CURRENT_SOURCE_DIR})
# The package's surface, the signals against `craft signal`, the episode files against h5py,
# the stream against `craft transform`, the episode writer example against `craft inspect`.
add_test(NAME python.signals_episodes
         COMMAND ${craft_pytest} test_package.py test_signals.py test_episode.py
                 test_tactile_stream.py test_onnx_exporter.py test_write_episodes.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.signals_episodes PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT "${craft_pytest_env}")
# The recorder from Python threads, examples/python/record_robot.py, and a recording killed at a
# random moment, then recovered by `craft inspect --recover`.
add_test(NAME python.recorder COMMAND ${craft_pytest} test_recorder.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.recorder PROPERTIES LABELS unit TIMEOUT 300 COST 20
                     ENVIRONMENT "${craft_pytest_env}")
# The runtime against craft_runtime_replay, the examples on bundles trained here, and
# docs/your-robot.md's commands on another skin.
add_test(NAME python.runtime_examples COMMAND ${craft_pytest} test_runtime.py test_examples.py
                 test_your_robot.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.runtime_examples PROPERTIES LABELS slow TIMEOUT 900 COST 70
                     ENVIRONMENT "${craft_pytest_env}")
# Three robots other than the simulator's (ALOHA, a 7-joint arm, a 6-joint arm), each from
# recordings through training, export and replay to craft.Runtime.
add_test(NAME python.robots COMMAND ${craft_pytest} test_robots.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.robots PROPERTIES LABELS slow TIMEOUT 900 COST 60
                     ENVIRONMENT "${craft_pytest_env}")
# The real-data example and scripts (issue 45): the unfastening converter on cycles in the data
# set's own format, the baseline and the report on fixtures whose answers are known.
add_test(NAME python.unfastening
         COMMAND ${craft_pytest} test_unfastening_convert.py test_unfastening_report.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.unfastening PROPERTIES LABELS unit TIMEOUT 300 COST 30
                     ENVIRONMENT "${craft_pytest_env}")
