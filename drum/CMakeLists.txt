# drum/: the drum scene, impact recording, run driver, sweeps and the `millsound` command-line tool.
millsound_module(drum PUBLIC millsound::kernels millsound::acoustics nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus)

# Umbrella target for embedders: find_package(millsound) + target_link_libraries(app millsound::millsound)
add_library(millsound_all INTERFACE)
target_link_libraries(millsound_all INTERFACE millsound::drum millsound::acoustics millsound::kernels)
set_target_properties(millsound_all PROPERTIES EXPORT_NAME millsound)
add_library(millsound::millsound ALIAS millsound_all)
install(TARGETS millsound_all EXPORT millsoundTargets)

# The command-line tool: a thin layer over the library API.
# One file per subcommand (cli/cmd_<name>.cpp), registered in the table in cli/main.cpp.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(millsound_cli ${cli_sources})
target_link_libraries(millsound_cli PRIVATE millsound::millsound millsound_options CLI11::CLI11)
target_compile_definitions(millsound_cli PRIVATE
  MILLSOUND_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes"
  MILLSOUND_INSTALL_SCENES_DIR="${CMAKE_INSTALL_FULL_DATADIR}/millsound/scenes")
set_target_properties(millsound_cli PROPERTIES OUTPUT_NAME millsound RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS millsound_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/millsound/scenes)

# The report's plotting script (run by `millsound report` with Debian's /usr/bin/python3, python3-numpy,
# python3-matplotlib). The CLI looks for it next to its own executable (<bindir>/<this relative path>, so an
# install moved with --prefix or DESTDIR still finds it), then in this source tree (the build-tree binary).
set(MILLSOUND_REPORT_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/millsound/report)
install(PROGRAMS report/plot_report.py report/plot_validation.py report/eq6_sensitivity.py report/regime.py DESTINATION ${MILLSOUND_REPORT_INSTALL_DIR})
cmake_path(ABSOLUTE_PATH MILLSOUND_REPORT_INSTALL_DIR BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX} OUTPUT_VARIABLE report_full_dir)
file(RELATIVE_PATH report_from_bindir ${CMAKE_INSTALL_FULL_BINDIR} ${report_full_dir})
target_compile_definitions(millsound_cli PRIVATE
  MILLSOUND_REPORT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/report"
  MILLSOUND_REPORT_FROM_BINDIR="${report_from_bindir}")
