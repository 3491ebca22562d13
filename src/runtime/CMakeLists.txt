# craft_runtime, the robot library behind include/craft/runtime.h. Its public include directory
# is include/ alone, and the layers it is built on link privately: a robot's control process
# sees the one header, and nothing for training, datasets or HDF5 is in it.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(craft_runtime STATIC ${sources})
target_include_directories(craft_runtime PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_compile_definitions(craft_runtime PRIVATE CRAFT_VERSION="${PROJECT_VERSION}")
target_link_libraries(craft_runtime
  PRIVATE craft_core craft_domain craft_signals craft_models craft_estimator craft_policy
          OpenSSL::Crypto)
craft_set_warnings(craft_runtime)
craft_compile_sources(craft_runtime)
set_property(GLOBAL APPEND PROPERTY CRAFT_MODULES craft_runtime)
