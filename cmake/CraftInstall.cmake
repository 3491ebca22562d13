# `cmake --install build --prefix P`: what a robot's own program needs to link the runtime, and
# the programs and data of the toolkit.
#
#   P/bin/craft, craft_runtime_replay
#   P/include/craft/runtime.h             the runtime's one header (standard library only)
#   P/lib/libcraft_runtime.so             the runtime, with the layers under it linked in; it
#                                         exports craft::runtime's API alone (craft_runtime.map)
#                                         and needs libtorch, FFTW and OpenSSL's libcrypto
#   P/lib/cmake/craft/                    find_package(craft CONFIG REQUIRED): craft::runtime
#   P/lib/pkgconfig/craft-runtime.pc      pkg-config --cflags --libs craft-runtime
#   P/share/craft/                        the assets, configs and the ONNX exporter
#
# The shared library needs position-independent objects, which every target has when the
# Python package is built (the default); a build without it installs no library.
include(CMakePackageConfigHelpers)

install(TARGETS craft_cli craft_runtime_replay RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/craft/runtime.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/craft)
install(DIRECTORY assets configs DESTINATION ${CMAKE_INSTALL_DATADIR}/craft)
install(FILES python/craft/onnx_export.py python/craft/torch_nets.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/craft/python/craft)

if(NOT CRAFT_BUILD_PYTHON)
  return()
endif()

set(map ${CMAKE_CURRENT_LIST_DIR}/package/craft_runtime.map)
add_library(craft_runtime_shared SHARED ${CMAKE_CURRENT_LIST_DIR}/package/runtime_library.cpp)
set_target_properties(craft_runtime_shared PROPERTIES
  OUTPUT_NAME craft_runtime
  EXPORT_NAME runtime
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  LINK_DEPENDS ${map}
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  # libtorch and the rest where they were found, when that is not a system folder.
  INSTALL_RPATH_USE_LINK_PATH TRUE)
target_include_directories(craft_runtime_shared
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The whole runtime module, and what it reaches of the layers under it (linked privately there).
target_link_libraries(craft_runtime_shared PRIVATE
  "$<LINK_LIBRARY:WHOLE_ARCHIVE,craft_runtime>" "-Wl,--version-script=${map}")
craft_set_warnings(craft_runtime_shared)

install(TARGETS craft_runtime_shared EXPORT craftTargets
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
configure_file(${CMAKE_CURRENT_LIST_DIR}/package/craft-runtime.pc.in
               ${CMAKE_BINARY_DIR}/package/craft-runtime.pc.in @ONLY)
# The prefix is known only at install time (--prefix): the .pc file is written then.
install(CODE "
  set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
  configure_file(\"${CMAKE_BINARY_DIR}/package/craft-runtime.pc.in\"
                 \"${CMAKE_BINARY_DIR}/package/craft-runtime.pc\" @ONLY)
  file(INSTALL \"${CMAKE_BINARY_DIR}/package/craft-runtime.pc\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig\")")
