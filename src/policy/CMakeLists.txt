target_sources(craft_runtime PRIVATE
  act_policy.cpp
  normalization.cpp
  policy_config.cpp)
target_sources(craft PRIVATE policy_run.cpp)
