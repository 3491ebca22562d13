# Sources of src/train are added to the craft library here (target_sources(craft PRIVATE ...)).
target_sources(craft PRIVATE
  classification.cpp
  run_folder.cpp
  split.cpp
  trainer.cpp)
