millsound_add_bench(kernels_bench SOURCES bench_kernels.cpp LIBS millsound::kernels)
# the anchor drum and bed builders are the kernels tests' (one definition of the scene)
target_include_directories(kernels_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/kernels)
