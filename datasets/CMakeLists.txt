target_sources(craft PRIVATE
  episode.cpp
  hdf5_util.cpp
  inspect_report.cpp)
