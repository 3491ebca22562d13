find_package(OpenSSL REQUIRED)
target_sources(craft PRIVATE
  bundle.cpp
  export.cpp
  mode_switch.cpp
  recovery.cpp
  runtime.cpp)
target_link_libraries(craft PRIVATE OpenSSL::Crypto)
