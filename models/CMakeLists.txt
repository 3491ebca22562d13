# Torch modules, one per header/source pair, and the checkpoint and named-tensor files.
# libzip checks the checkpoints' CRC-32s, which libtorch's reader skips.
craft_module(models DEPENDS core PRIVATE_LIBS PkgConfig::LIBZIP)
