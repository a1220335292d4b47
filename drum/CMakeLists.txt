# drum/: the mill (drum/src, drum/include/millsound/drum): the drum scene, the fill, the run driver, impact
# recording and the scene -> kernels / scene -> acoustics adapters. Composes kernels/ and acoustics/.
millsound_module(drum PUBLIC millsound::values millsound::kernels millsound::acoustics nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus)

# The mill's private headers (drum/src/*.hpp, its engine side: adapters, fill, bed measures and bed engine, impact
# recorder, single-contact scenes, checkpoint), for the white-box tests and benchmarks only, which include them as
# "drum/src/<name>.hpp". Neither installed nor exported: the mill's public API (drum/include) reaches no kernels
# header; the value types it speaks of (Material, Vec3) are millsound::values' (cmake/CheckIncludes.cmake).
add_library(millsound_drum_internals INTERFACE)
target_include_directories(millsound_drum_internals INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(millsound_drum_internals INTERFACE millsound::drum millsound::kernels)

# Where the study's report scripts are installed (the CLI finds them relative to its own executable).
set(MILLSOUND_REPORT_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/millsound/report)

# drum/study/: the paper's study (sweeps, per-condition analysis, regimes, Eq. 6, report, convergence) over the
# mill's public API.
add_subdirectory(study)

# drum/validation/: the Chung & Ooi (2011) single-contact benchmarks over the mill's single-contact driver.
add_subdirectory(validation)

# Umbrella target for embedders: find_package(millsound) + target_link_libraries(app millsound::millsound)
add_library(millsound_all INTERFACE)
target_link_libraries(millsound_all INTERFACE millsound::study millsound::validation millsound::drum millsound::acoustics millsound::kernels)
set_target_properties(millsound_all PROPERTIES EXPORT_NAME millsound)
add_library(millsound::millsound ALIAS millsound_all)
install(TARGETS millsound_all EXPORT millsoundTargets)

# drum/cli/: the `millsound` command-line tool, a thin layer over the mill's and the study's API.
add_subdirectory(cli)
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/millsound/scenes)
