# kernels/: particle storage (SoA), neighbour search, contact and wall kernels, integrator. Knows nothing of drums or sound.
millsound_module(kernels PUBLIC Eigen3::Eigen TBB::tbb Threads::Threads)
