# millsound — DEM of a rotating grinding drum, particle–wall impacts, and the acoustic emission they make.
cmake_minimum_required(VERSION 3.25)
project(millsound VERSION 0.1.0 DESCRIPTION "DEM grinding-mill acoustic emission engine" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (Release by default)" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MILLSOUND_NATIVE "Tune for this machine's CPU (-march=native); off = portable x86-64 binary" OFF)
option(MILLSOUND_WERROR "Treat warnings as errors" OFF)
option(MILLSOUND_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MILLSOUND_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(MILLSOUND_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(MILLSOUND_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(MillsoundModule)

# ---- dependencies (all Debian packages; see README "Dependencies") ----
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET GLOBAL fftw3)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET GLOBAL sndfile)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

# ---- one interface target carries the project's compile flags ----
add_library(millsound_options INTERFACE)
target_compile_options(millsound_options INTERFACE -Wall -Wextra $<$<BOOL:${MILLSOUND_WERROR}>:-Werror>)
if(MILLSOUND_NATIVE)
  target_compile_options(millsound_options INTERFACE -march=native)
endif()
if(MILLSOUND_SANITIZE)
  target_compile_options(millsound_options INTERFACE -fsanitize=${MILLSOUND_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(millsound_options INTERFACE -fsanitize=${MILLSOUND_SANITIZE})
endif()
install(TARGETS millsound_options EXPORT millsoundTargets)

# ---- the three modules: kernels (DEM engine) <- acoustics (AE from impact lists) <- drum (mill, CLI) ----
add_subdirectory(kernels)
add_subdirectory(acoustics)
add_subdirectory(drum)

# ---- the include boundaries between the modules (cmake/CheckIncludes.cmake: its rules and their reasons),
# checked by every build whose sources changed: kernels and acoustics include nothing above them, the mill
# nothing of the study, the study and the CLI no kernels header ----
file(GLOB_RECURSE boundary_sources CONFIGURE_DEPENDS kernels/*.[ch]pp acoustics/*.[ch]pp drum/*.[ch]pp)
set(boundary_stamp ${CMAKE_BINARY_DIR}/module_boundaries.ok)
add_custom_command(OUTPUT ${boundary_stamp}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DSTAMP=${boundary_stamp} -P ${PROJECT_SOURCE_DIR}/cmake/CheckIncludes.cmake
  DEPENDS ${boundary_sources} ${PROJECT_SOURCE_DIR}/cmake/CheckIncludes.cmake
  COMMENT "Checking the include boundaries between the modules" VERBATIM)
add_custom_target(module_boundaries ALL DEPENDS ${boundary_stamp})

if(MILLSOUND_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MILLSOUND_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- install + exported package: find_package(millsound) gives millsound::millsound ----
set(MILLSOUND_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/millsound)
install(EXPORT millsoundTargets NAMESPACE millsound:: DESTINATION ${MILLSOUND_CMAKE_DIR})
configure_package_config_file(cmake/millsoundConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/millsoundConfig.cmake
  INSTALL_DESTINATION ${MILLSOUND_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/millsoundConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/millsoundConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/millsoundConfigVersion.cmake
  DESTINATION ${MILLSOUND_CMAKE_DIR})
