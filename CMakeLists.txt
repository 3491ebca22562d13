cmake_minimum_required(VERSION 3.18)
project(craft VERSION 0.1.0 LANGUAGES C CXX)

option(CRAFT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CRAFT_BUILD_BENCHMARKS "Build craft_bench (Google Benchmark)" ON)
option(CRAFT_ALL_WARNINGS "Enable -Wall -Wextra" ON)
option(CRAFT_FATAL_WARNINGS "Treat warnings as errors" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Every dependency is a Debian bookworm package (scripts/install_deps.sh).
find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_package(Threads REQUIRED)

include(cmake/CraftWarnings.cmake)

# The robot runtime (include/craft/runtime.h) and only what it needs: the transforms, the
# estimator, the policy and bundles. No simulator, no rendering, no CLI, no training runs; a
# robot's control process links this alone.
add_library(craft_runtime STATIC)
target_include_directories(craft_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                ${CMAKE_CURRENT_SOURCE_DIR}
                                                ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(craft_runtime PUBLIC CRAFT_VERSION="${PROJECT_VERSION}"
                                                CRAFT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(craft_runtime
  PUBLIC ${TORCH_LIBRARIES} Eigen3::Eigen nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES}
  PRIVATE opencv_core opencv_imgproc PkgConfig::FFTW3F Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(craft_runtime SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_include_directories(craft_runtime SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
craft_set_warnings(craft_runtime)

# The toolkit: one library (over the runtime), thin apps on top.
add_library(craft STATIC)
target_link_libraries(craft
  PUBLIC craft_runtime
  PRIVATE ${OpenCV_LIBS} PkgConfig::FFTW3F Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(craft SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
craft_set_warnings(craft)

add_subdirectory(src)
add_subdirectory(datasets)
add_subdirectory(models)
add_subdirectory(apps)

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
