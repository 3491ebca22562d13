add_subdirectory(craft)
