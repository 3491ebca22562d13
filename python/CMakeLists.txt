# The Python package `craft` (docs/python.md): the extension craft._craft (pybind11) over the
# signals, the episode files, the streaming transform and the robot runtime, and the package's
# Python files beside it. The build assembles the importable package in build/python:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import craft"
set(CRAFT_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/craft)
file(GLOB craft_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no link-time optimisation, which would re-optimise every module it links (minutes).
pybind11_add_module(craft_python MODULE NO_EXTRAS ${craft_python_sources})
set_target_properties(craft_python PROPERTIES OUTPUT_NAME _craft
                                              LIBRARY_OUTPUT_DIRECTORY ${CRAFT_PYTHON_PACKAGE_DIR})
target_link_libraries(craft_python PRIVATE craft_runtime craft_recorder craft_datasets craft_signals)
target_compile_definitions(craft_python PRIVATE CRAFT_VERSION="${PROJECT_VERSION}")
craft_set_warnings(craft_python)

# The package's Python files and stubs, copied on every build so that edits show at once.
file(GLOB craft_python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/craft/*)
set(craft_python_copies)
foreach(file IN LISTS craft_python_files)
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${CRAFT_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file}
                             ${CRAFT_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${file})
  list(APPEND craft_python_copies ${CRAFT_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(craft_python_files ALL DEPENDS ${craft_python_copies})
add_dependencies(craft_python craft_python_files)

# `cmake --install`: where /usr/bin/python3 looks for packages under the prefix (Debian:
# /usr/lib/python3/dist-packages for /usr, lib/python3.X/dist-packages for /usr/local and others).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(craft_python_default_dir lib/python3/dist-packages)
else()
  set(craft_python_default_dir
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(CRAFT_PYTHON_INSTALL_DIR ${craft_python_default_dir}
    CACHE STRING "Where `cmake --install` puts the craft package, relative to the prefix")
install(TARGETS craft_python LIBRARY DESTINATION ${CRAFT_PYTHON_INSTALL_DIR}/craft)
install(FILES ${craft_python_files} DESTINATION ${CRAFT_PYTHON_INSTALL_DIR}/craft)
