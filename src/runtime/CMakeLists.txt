find_package(OpenSSL REQUIRED)
target_sources(craft_runtime PRIVATE
  bundle.cpp
  mode_switch.cpp
  recovery.cpp
  runtime.cpp)
target_link_libraries(craft_runtime PRIVATE OpenSSL::Crypto)
target_sources(craft PRIVATE export.cpp)
