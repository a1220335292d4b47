millsound_add_bench(kernels_bench SOURCES bench_kernels.cpp LIBS millsound::kernels)
