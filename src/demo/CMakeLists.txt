target_sources(craft PRIVATE demo.cpp)
