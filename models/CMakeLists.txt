# Torch modules, one per header/source pair.
target_sources(craft_runtime PRIVATE
  act.cpp
  act_options.cpp
  cwt_cnn.cpp
  resnet18.cpp
  seq_mlp.cpp
  state_dict.cpp)
