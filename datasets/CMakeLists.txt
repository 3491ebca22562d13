target_sources(craft_runtime PRIVATE
  episode.cpp
  estimator_dataset.cpp
  hdf5_util.cpp)
target_sources(craft PRIVATE
  inspect_report.cpp
  policy_dataset.cpp)
