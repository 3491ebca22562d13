cmake_minimum_required(VERSION 3.24)  # $<LINK_LIBRARY:WHOLE_ARCHIVE> (Debian bookworm: 3.25)
project(craft VERSION 0.1.0 LANGUAGES C CXX)

option(CRAFT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CRAFT_BUILD_BENCHMARKS "Build craft_bench (Google Benchmark)" ON)
option(CRAFT_ALL_WARNINGS "Enable -Wall -Wextra" ON)
option(CRAFT_FATAL_WARNINGS "Treat warnings as errors" OFF)
option(CRAFT_SANITIZE "Build everything with AddressSanitizer and UBSan" OFF)
option(CRAFT_FUZZ "Build the libFuzzer harnesses of fuzz/ (clang; implies CRAFT_SANITIZE)" OFF)
option(CRAFT_BUILD_PYTHON "Build the Python package craft (pybind11) into build/python" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)

# Every dependency is a Debian bookworm package (scripts/install_deps.sh).
find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
# Not find_package(libzip): Debian's config file needs the zipcmp tools installed too.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(Threads REQUIRED)
# torch_cpu, not ${TORCH_LIBRARIES}: the latter carries CUDA's libraries when libtorch has them.
add_library(craft_torch INTERFACE)
target_link_libraries(craft_torch INTERFACE ${TORCH_LIBRARIES})
add_library(craft_opencv INTERFACE)
target_link_libraries(craft_opencv INTERFACE ${OpenCV_LIBS})
target_include_directories(craft_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
add_library(craft_libhdf5 INTERFACE)
target_link_libraries(craft_libhdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_include_directories(craft_libhdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
include(cmake/CraftSanitize.cmake)
# The Python extension links the static modules into a shared object, so they are built with
# -fPIC. Not in a sanitizer build, whose runtime a stock /usr/bin/python3 does not load.
if(CRAFT_SANITIZE)
  set(CRAFT_BUILD_PYTHON OFF)
endif()
if(CRAFT_BUILD_PYTHON)
  # -fPIC for every target, not POSITION_INDEPENDENT_CODE (-fPIE for programs): the programs and
  # libraries share one precompiled <torch/torch.h>, which gcc refuses across -fpie and -fpic.
  add_compile_options(-fPIC)
  # Debian's python3, the one python3-pybind11, python3-numpy and the tests' references serve.
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the craft package is built for")
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
endif()
include(cmake/CraftBuildSpeed.cmake)

include(cmake/CraftWarnings.cmake)
include(cmake/CraftModule.cmake)

# The modules, one folder each, bottom layer first (docs/architecture.md). craft_runtime, the
# robot library, is the runtime folder over core .. policy: no training, datasets or HDF5.
add_subdirectory(src/core)
add_subdirectory(src/domain)
add_subdirectory(src/hdf5)
add_subdirectory(src/recorder)
add_subdirectory(src/signals)
add_subdirectory(models)
add_subdirectory(src/estimator)
add_subdirectory(src/policy)
add_subdirectory(src/runtime)
add_subdirectory(datasets)
add_subdirectory(src/export)
add_subdirectory(src/distributed)
add_subdirectory(src/train)
add_subdirectory(src/sim)
add_subdirectory(src/viz)
add_subdirectory(src/rollout)
add_subdirectory(src/demo)

# Everything, for the apps, the tests and the benchmarks.
add_library(craft INTERFACE)
get_property(craft_modules GLOBAL PROPERTY CRAFT_MODULES)
target_link_libraries(craft INTERFACE ${craft_modules})

add_subdirectory(apps)
if(CRAFT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(CRAFT_FUZZ)
  add_subdirectory(fuzz)
endif()

# `cmake --install`: the programs, the robot library with its header, CMake package and
# pkg-config file, and the data the programs find beside them (<prefix>/share/craft).
include(cmake/CraftInstall.cmake)

if(CRAFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  include(cmake/CraftTesting.cmake)
  add_subdirectory(tests)
endif()

if(CRAFT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
