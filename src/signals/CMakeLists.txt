target_sources(craft PRIVATE
  butterworth.cpp
  cwt.cpp
  kde.cpp
  render.cpp
  tactile.cpp)
