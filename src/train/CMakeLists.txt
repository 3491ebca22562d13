# The trainer's configs and checkpoints are part of the runtime (bundles hold trained weights);
# the metrics and splits of training runs are not.
target_sources(craft_runtime PRIVATE
  run_folder.cpp
  trainer.cpp)
target_sources(craft PRIVATE
  classification.cpp
  split.cpp)
