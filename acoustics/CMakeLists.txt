# acoustics/: AE model (Eqs. 1-3), synthesis, spectra, peaks, calibration, regression (Eq. 6). Needs only an impact list.
millsound_module(acoustics PUBLIC Eigen3::Eigen TBB::tbb PkgConfig::FFTW3 PkgConfig::SNDFILE nlohmann_json::nlohmann_json)

# The direct and modal kernels and the source preparation are compiled a second time for AVX2+FMA (the
# src/*_avx2.cpp files) and picked at run time when the CPU has both, so the default portable (x86-64
# baseline) build still runs them at full width.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  file(GLOB acoustics_avx2_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*_avx2.cpp)
  set_source_files_properties(${acoustics_avx2_sources} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
endif()
