target_sources(craft PRIVATE
  estimator_config.cpp
  estimator_model.cpp
  estimator_run.cpp
  online_filter.cpp
  sweep.cpp)
