# Robustness benchmarks: what each left-out feature saves at the level of a whole run.
millsound_add_bench(bench_robustness SOURCES bench_run_specialisation.cpp LIBS millsound::millsound)
