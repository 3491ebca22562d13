# `cmake --install build --prefix P`: what a robot's own program needs to link the runtime, and
# the programs and data of the toolkit.
#
#   P/bin/craft, craft_runtime_replay
#   P/include/craft/runtime.h             the runtime's one header (standard library only)
#   P/lib/libcraft_runtime.so             the runtime, with the layers under it linked in; it
#                                         exports craft::runtime's API alone (craft_runtime.map)
#                                         and needs libtorch, FFTW and OpenSSL's libcrypto
#   P/include/craft/recorder.h            the recorder's one header (standard library only)
#   P/lib/libcraft_recorder.so            the episode recorder (src/recorder), exporting
#                                         craft::recorder's API alone; needs HDF5 (and
#                                         libtorch, which src/core links for every layer)
#   P/lib/cmake/craft/                    find_package(craft CONFIG REQUIRED): craft::runtime,
#                                         craft::recorder
#   P/lib/pkgconfig/craft-runtime.pc      pkg-config --cflags --libs craft-runtime (and
#                   craft-recorder.pc     craft-recorder)
#   P/share/craft/                        the assets, configs and the ONNX exporter
#
# The shared library needs position-independent objects, which every target has when the
# Python package is built (the default); a build without it installs no library.
include(CMakePackageConfigHelpers)

install(TARGETS craft_cli craft_runtime_replay RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/craft/runtime.h include/craft/recorder.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/craft)
install(DIRECTORY assets configs DESTINATION ${CMAKE_INSTALL_DATADIR}/craft)
install(FILES python/craft/onnx_export.py python/craft/torch_nets.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/craft/python/craft)

if(NOT CRAFT_BUILD_PYTHON)
  return()
endif()

# craft_<name>_shared: the module craft_<name> linked whole into libcraft_<name>.so (the target
# craft::<name> of the package), which exports only what package/craft_<name>.map lists: the
# public header's API. The layers under the module stay private to it.
function(craft_shared_library name)
  set(map ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/package/craft_${name}.map)
  add_library(craft_${name}_shared SHARED
              ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/package/${name}_library.cpp)
  set_target_properties(craft_${name}_shared PROPERTIES
    OUTPUT_NAME craft_${name}
    EXPORT_NAME ${name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    LINK_DEPENDS ${map}
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
    # libtorch and the rest where they were found, when that is not a system folder.
    INSTALL_RPATH_USE_LINK_PATH TRUE)
  target_include_directories(craft_${name}_shared
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(craft_${name}_shared PRIVATE
    "$<LINK_LIBRARY:WHOLE_ARCHIVE,craft_${name}>" "-Wl,--version-script=${map}")
  craft_set_warnings(craft_${name}_shared)
endfunction()
craft_shared_library(runtime)
craft_shared_library(recorder)

install(TARGETS craft_runtime_shared craft_recorder_shared EXPORT craftTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT craftTargets NAMESPACE craft:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/craft)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/package/craftConfig.cmake.in
  ${CMAKE_BINARY_DIR}/package/craftConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/craft)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/package/craftConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/package/craftConfig.cmake
              ${CMAKE_BINARY_DIR}/package/craftConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/craft)
set(prefix "@prefix@")  # kept for the install step, which knows the prefix
# The prefix is known only at install time (--prefix): the .pc files are written then.
foreach(pc craft-runtime craft-recorder)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/package/${pc}.pc.in
                 ${CMAKE_BINARY_DIR}/package/${pc}.pc.in @ONLY)
  install(CODE "
    set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
    configure_file(\"${CMAKE_BINARY_DIR}/package/${pc}.pc.in\"
                   \"${CMAKE_BINARY_DIR}/package/${pc}.pc\" @ONLY)
    file(INSTALL \"${CMAKE_BINARY_DIR}/package/${pc}.pc\"
         DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig\")")
endforeach()
