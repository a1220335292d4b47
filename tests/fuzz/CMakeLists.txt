# libFuzzer targets (clang only, MILLSOUND_BUILD_FUZZ=ON). The corpus and crash regressions are replayed by
# robustness_tests (tests/robustness/test_fuzz_regressions.cpp) in every normal build. Command: ROBUSTNESS.md.
#
# Each target compiles the sources under test itself (the impacts CSV reader; the scene parser), so they get
# libFuzzer's coverage instrumentation without instrumenting the whole project, and build in a minute.
if(NOT MILLSOUND_BUILD_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MILLSOUND_BUILD_FUZZ needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++-14")
  return()
endif()
set(fuzz_impacts_csv_sources ${PROJECT_SOURCE_DIR}/acoustics/src/impacts.cpp ${PROJECT_SOURCE_DIR}/acoustics/src/atomic_file.cpp)
set(fuzz_scene_sources ${PROJECT_SOURCE_DIR}/drum/src/scene.cpp ${fuzz_impacts_csv_sources})
foreach(target impacts_csv scene)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp ${fuzz_${target}_sources})
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/kernels/include
                             ${PROJECT_SOURCE_DIR}/acoustics/include ${PROJECT_SOURCE_DIR}/drum/include)
  target_link_libraries(fuzz_${target} PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus millsound_options)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
# the scene's default dt is the engine's stable step of its engine configuration (drum/src/adapters.cpp): the
# rest of the mill comes from the (uninstrumented) library
target_link_libraries(fuzz_scene PRIVATE millsound::drum)
