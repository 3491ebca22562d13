# CRAFT_SANITIZE: every CRAFT target under AddressSanitizer and UBSan, for the sanitizer stage of
# CI (scripts/sanitize.sh). CRAFT_FUZZ adds libFuzzer's coverage instrumentation to it, so the
# harnesses of fuzz/ see coverage of the whole library. libtorch, HDF5 and OpenCV are Debian's
# uninstrumented builds: ASan still sees their heap through its malloc, not their internals.
if(CRAFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CRAFT_FUZZ needs clang (CC=clang CXX=clang++): libFuzzer is clang's")
  endif()
  set(CRAFT_SANITIZE ON)
endif()
if(CRAFT_SANITIZE)
  # -fno-sanitize=vptr: UBSan's vptr check reads the type_info of polymorphic objects, and
  # libtorch's (c10::TensorImpl, torch::nn::Module) are defined in the gcc-built library, so it
  # reports casts between them that are correct. -fno-sanitize-recover: a UBSan report fails the
  # test or the fuzz run instead of scrolling past.
  set(craft_sanitize_flags -fsanitize=address,undefined -fno-sanitize=vptr
                           -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(${craft_sanitize_flags})
  add_link_options(-fsanitize=address,undefined)
  if(CRAFT_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()
