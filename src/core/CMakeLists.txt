target_sources(craft_runtime PRIVATE
  compute.cpp
  config.cpp
  fs.cpp
  npy.cpp
  progress.cpp
  stats.cpp
  text.cpp
  worker_thread.cpp)
