# Robustness suite (issue 6): fuzz-corpus replay, bad input through the CLI, stiff and extreme engine cases,
# run-time guards, compile-time variant equivalence. Every tests/robustness/test_*.cpp goes into one executable.
file(GLOB robustness_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
millsound_add_test(robustness_tests SOURCES ${robustness_test_sources} LIBS millsound::millsound millsound_drum_internals)
target_include_directories(robustness_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../fuzz)
# CLI-level tests run the real executable on generated files.
target_compile_definitions(robustness_tests PRIVATE MILLSOUND_CLI="$<TARGET_FILE:millsound_cli>")
add_dependencies(robustness_tests millsound_cli)

# libFuzzer targets (only with -DMILLSOUND_BUILD_FUZZ=ON and clang; see ROBUSTNESS.md).
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../fuzz ${CMAKE_CURRENT_BINARY_DIR}/../fuzz)
