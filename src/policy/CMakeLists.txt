target_sources(craft PRIVATE
  act_policy.cpp
  normalization.cpp
  policy_config.cpp
  policy_run.cpp)
