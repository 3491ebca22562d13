target_sources(craft PRIVATE
  compute.cpp
  config.cpp
  fs.cpp
  npy.cpp
  progress.cpp
  text.cpp)
