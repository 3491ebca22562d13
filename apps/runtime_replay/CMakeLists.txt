# Links craft_runtime alone: proof that a robot's control process needs nothing more.
add_executable(craft_runtime_replay main.cpp)
target_link_libraries(craft_runtime_replay PRIVATE craft_runtime)
craft_set_warnings(craft_runtime_replay)
