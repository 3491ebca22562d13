target_sources(craft_runtime PRIVATE
  estimator_config.cpp
  estimator_model.cpp
  online_filter.cpp)
target_sources(craft PRIVATE
  estimator_run.cpp
  sweep.cpp)
