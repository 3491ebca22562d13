# The robot-side example: an exported bundle stepped over a recorded episode at the control
# rate. The control loop uses craft_runtime alone; craft_datasets only reads the episode file.
add_executable(craft_runtime_replay main.cpp)
target_link_libraries(craft_runtime_replay PRIVATE craft_runtime craft_datasets craft_core)
craft_set_warnings(craft_runtime_replay)
