# GoogleTest suite: one executable per module, each test registered with ctest.
include(GoogleTest)
# Sanitizer builds: LeakSanitizer reads tests/lsan.supp (known, deliberate allocations; see the file) in every
# test and in the `millsound` runs the tests start (they inherit the environment).
set(MILLSOUND_TEST_PROPERTIES ENVIRONMENT "MILLSOUND_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(MILLSOUND_SANITIZE MATCHES "address|leak")
  list(APPEND MILLSOUND_TEST_PROPERTIES ENVIRONMENT_MODIFICATION "LSAN_OPTIONS=set:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
# millsound_add_test(name SOURCES ... LIBS ...): a gtest executable discovered into ctest.
function(millsound_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} millsound_options GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MILLSOUND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${MILLSOUND_TEST_PROPERTIES})
endfunction()
# The include-boundary check itself (cmake/CheckIncludes.cmake) on a planted tree: a study file that reaches an
# engine header only through a mill header fails it, named with its chain (main 75ddeff's check passed it).
add_test(NAME module_boundaries.transitive
  COMMAND ${CMAKE_COMMAND} -DCHECK=${PROJECT_SOURCE_DIR}/cmake/CheckIncludes.cmake -DWORK=${CMAKE_CURRENT_BINARY_DIR}/boundaries_planted
          -P ${CMAKE_CURRENT_SOURCE_DIR}/boundaries/planted.cmake)
foreach(module kernels acoustics drum study validation robustness package)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
