# The MuJoCo unscrew simulator (Debian libmujoco-dev 2.2.2) with offscreen EGL rendering, the
# scripted expert and demonstration generation.
find_package(mujoco REQUIRED)
# Debian's mujoco config lists /usr/include/libqhull_r/, which the package does not install; the
# public headers only need <mujoco/...>.
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _mujoco_includes EXCLUDE REGEX "qhull")
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_includes}")
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
craft_module(sim DEPENDS core domain recorder runtime datasets
  PUBLIC_LIBS Eigen3::Eigen PRIVATE_LIBS mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
