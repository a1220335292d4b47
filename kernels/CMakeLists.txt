# kernels/: particle storage (SoA), neighbour search, contact and wall kernels, integrator. Knows nothing of drums or sound.
# kernels/values/: the plain value types (Material, Vec3) the engine shares with the mill's public API.
add_subdirectory(values)
millsound_module(kernels PUBLIC millsound::values Eigen3::Eigen TBB::tbb Threads::Threads)
# Lets the batched contact law (src/pair_sweep.hpp) vectorise without changing any result: -fno-math-errno drops
# sqrt's errno side path; -fno-trapping-math lets the branch-free selects of computed values become blends
# (we never enable FP traps). Neither allows reassociation or contraction, so results stay IEEE-exact.
# -ffp-contract=off: no fused multiply-add, so the AVX2 clones of the hot passes (src/variant.hpp) and a
# -march=native build compute bitwise the same results as the portable baseline.
target_compile_options(millsound_kernels PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)
# clang 14 warns where it does not vectorise a loop of flush_pair_batch (src/pair_sweep.hpp) despite its
# MILLSOUND_IVDEP hint (-Wpass-failed, 16 times in each of the per-particle-materials variant files
# variant_4.cpp and variant_5.cpp): an unmet optimisation hint, not a defect, but it failed -DMILLSOUND_WERROR=ON
# builds with clang. The hint stays for the loops clang does vectorise with it.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(millsound_kernels PRIVATE -Wno-pass-failed)
endif()
