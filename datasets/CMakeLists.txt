target_sources(craft PRIVATE
  episode.cpp
  estimator_dataset.cpp
  hdf5_util.cpp
  inspect_report.cpp
  policy_dataset.cpp)
