craft_add_test(test_cli SOURCES test_cli.cpp LABELS unit COST 12)
# The CLI when things go wrong (issue 48): failed starts, stop signals, tiny data, logs, flags.
# craft label on the simulator: onsets against its own labels, for each skin (issue 45).
craft_add_test(test_label_cli SOURCES test_label_cli.cpp LABELS sim COST 10)
craft_add_test(test_cli_failures SOURCES test_cli_failures.cpp LABELS sim COST 60)

craft_add_test(test_install SOURCES test_install.cpp LABELS slow sim TIMEOUT 900 COST 30)
target_compile_definitions(test_install PRIVATE CRAFT_CMAKE_COMMAND="${CMAKE_COMMAND}"
                                                CRAFT_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(test_install craft_runtime_replay)
if(TARGET craft_runtime_shared)  # the robot library is installed (cmake/CraftInstall.cmake)
  target_compile_definitions(test_install PRIVATE CRAFT_INSTALLS_RUNTIME_LIBRARY=1)
  add_dependencies(test_install craft_runtime_shared)
endif()
if(CRAFT_BUILD_PYTHON)
  target_compile_definitions(test_install PRIVATE CRAFT_PYTHON_INSTALL_DIR="${CRAFT_PYTHON_INSTALL_DIR}")
  add_dependencies(test_install craft_python)
endif()
