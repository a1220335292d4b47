# Acoustics tests: every tests/acoustics/test_*.cpp goes into one executable (add a file, re-run cmake).
file(GLOB acoustics_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(acoustics_test_sources)
  millsound_add_test(acoustics_tests SOURCES ${acoustics_test_sources} LIBS millsound::acoustics)
endif()
