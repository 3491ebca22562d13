# Torch modules, one per header/source pair, and the checkpoint and named-tensor files.
craft_module(models DEPENDS core)
