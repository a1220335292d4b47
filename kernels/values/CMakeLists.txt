# kernels/values/: the plain value types the engine computes with and the mill's public API speaks of (the contact
# material with its allowed ranges, the 3-vector). Header-only, depending on nothing: the mill's API names them
# without reaching the engine (cmake/CheckIncludes.cmake), and each keeps one home.
add_library(millsound_values INTERFACE)
add_library(millsound::values ALIAS millsound_values)
target_include_directories(millsound_values INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(millsound_values PROPERTIES EXPORT_NAME values)
install(TARGETS millsound_values EXPORT millsoundTargets)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
