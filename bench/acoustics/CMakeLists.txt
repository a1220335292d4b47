# Acoustics benchmarks: every bench/acoustics/bench_*.cpp goes into one executable.
file(GLOB acoustics_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(acoustics_bench_sources)
  millsound_add_bench(acoustics_bench SOURCES ${acoustics_bench_sources} LIBS millsound::acoustics)
endif()
