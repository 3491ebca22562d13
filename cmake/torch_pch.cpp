// The translation unit that cmake/CraftBuildSpeed.cmake compiles <torch/torch.h> into a
// precompiled header with; it has no code of its own.
