# The command-line tool: a thin layer over the library API.
# One file per subcommand (cmd_<name>.cpp), registered in the table in main.cpp.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(millsound_cli ${cli_sources})
target_link_libraries(millsound_cli PRIVATE millsound::millsound millsound_options CLI11::CLI11)
target_compile_definitions(millsound_cli PRIVATE
  MILLSOUND_SCENES_DIR="${PROJECT_SOURCE_DIR}/drum/scenes"
  MILLSOUND_INSTALL_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/millsound/scenes")
set_target_properties(millsound_cli PROPERTIES OUTPUT_NAME millsound RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS millsound_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The report's and the validation's plotting scripts: the CLI looks for them next to its own executable (<bindir>/<this relative
# path>, so an install moved with --prefix or DESTDIR still finds it), then in the source tree (the build-tree
# binary): drum/study/report/ and drum/validation/.
cmake_path(ABSOLUTE_PATH MILLSOUND_REPORT_INSTALL_DIR BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX} OUTPUT_VARIABLE report_full_dir)
file(RELATIVE_PATH report_from_bindir ${CMAKE_INSTALL_FULL_BINDIR} ${report_full_dir})
target_compile_definitions(millsound_cli PRIVATE
  MILLSOUND_REPORT_SOURCE_DIR="${PROJECT_SOURCE_DIR}/drum/study/report"
  MILLSOUND_VALIDATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}/drum/validation"
  MILLSOUND_REPORT_FROM_BINDIR="${report_from_bindir}")
