target_sources(craft PRIVATE plot.cpp)
