# craft_module(<name> [ROBOT_LIBRARY] [DEPENDS <modules...>] [PUBLIC_LIBS <targets...>]
#              [PRIVATE_LIBS <targets...>])
# One folder, one static library craft_<name>, built from every .cpp of the folder. DEPENDS
# names the CRAFT modules below it that it includes (docs/architecture.md); the layer check
# (tests/architecture) holds the includes to them. A ROBOT_LIBRARY (the runtime) publishes
# include/ alone and links the modules under it privately, so a robot's program sees its one
# public header and nothing of the layers it is built on.
function(craft_module name)
  cmake_parse_arguments(M "ROBOT_LIBRARY" "" "DEPENDS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(craft_${name} STATIC ${sources})
  if(M_ROBOT_LIBRARY)
    target_include_directories(craft_${name}
                               PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
    set(dep_scope PRIVATE)
  else()
    target_include_directories(craft_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}
                                                    ${PROJECT_SOURCE_DIR}/include)
    set(dep_scope PUBLIC)
  endif()
  target_compile_definitions(craft_${name} PRIVATE CRAFT_VERSION="${PROJECT_VERSION}")
  foreach(dep IN LISTS M_DEPENDS)
    target_link_libraries(craft_${name} ${dep_scope} craft_${dep})
  endforeach()
  target_link_libraries(craft_${name} PUBLIC ${M_PUBLIC_LIBS} PRIVATE ${M_PRIVATE_LIBS})
  craft_set_warnings(craft_${name})
  craft_compile_sources(craft_${name})
  set_property(GLOBAL APPEND PROPERTY CRAFT_MODULES craft_${name})
endfunction()
