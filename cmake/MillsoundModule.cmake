# millsound_module(NAME DEPS...): the static library millsound_<NAME> (exported as millsound::<NAME>) built
# from <module>/src/*.cpp with public headers in <module>/include/millsound/<NAME>/.
function(millsound_module name)
  cmake_parse_arguments(M "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(millsound_${name} STATIC ${sources})
  add_library(millsound::${name} ALIAS millsound_${name})
  target_include_directories(millsound_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(millsound_${name} PUBLIC ${M_PUBLIC} PRIVATE millsound_options ${M_PRIVATE})
  set_target_properties(millsound_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS millsound_${name} EXPORT millsoundTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
