# drum/ benchmarks: full-step throughput on the LIGGGHTS anchor scene, impact recording on vs off.
millsound_add_bench(bench_drum SOURCES bench_drum.cpp LIBS millsound_drum_internals)
