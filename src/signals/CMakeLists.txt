target_sources(craft_runtime PRIVATE
  butterworth.cpp
  cwt.cpp
  kde.cpp
  tactile.cpp)
target_sources(craft PRIVATE render.cpp)
