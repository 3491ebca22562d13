add_subdirectory(craft)
add_subdirectory(runtime_replay)
