# A robot's own control program, built against an installed CRAFT:
#
#   cmake --install build --prefix P
#   cmake -S examples/cpp -B robot_build -DCMAKE_PREFIX_PATH=P && cmake --build robot_build
#   robot_build/robot_loop BUNDLE --seconds 2
#   robot_build/record_loop episode.hdf5 --seconds 2
cmake_minimum_required(VERSION 3.18)
project(craft_robot_loop LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(craft CONFIG REQUIRED)
add_executable(robot_loop robot_loop.cpp)
target_link_libraries(robot_loop PRIVATE craft::runtime)
add_executable(record_loop record_loop.cpp)
target_link_libraries(record_loop PRIVATE craft::recorder)
find_package(Threads REQUIRED)
target_link_libraries(record_loop PRIVATE Threads::Threads)
