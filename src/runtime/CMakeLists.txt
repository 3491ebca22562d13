find_package(OpenSSL REQUIRED)
target_sources(craft PRIVATE
  bundle.cpp
  mode_switch.cpp)
target_link_libraries(craft PRIVATE OpenSSL::Crypto)
