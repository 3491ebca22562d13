# The MuJoCo unscrew simulator (Debian libmujoco-dev 2.2.2) with offscreen EGL rendering.
find_package(mujoco REQUIRED)
# Debian's mujoco config lists /usr/include/libqhull_r/, which the package does not install; the
# public headers only need <mujoco/...>.
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _mujoco_includes EXCLUDE REGEX "qhull")
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_includes}")
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
target_sources(craft PRIVATE
  driver_model.cpp
  generate.cpp
  mujoco_renderer.cpp
  parallel.cpp
  recovery.cpp
  scripted_expert.cpp
  sim_config.cpp
  tactile_model.cpp
  unscrew_sim.cpp)
target_link_libraries(craft PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
