# acoustics/: AE model (Eqs. 1-3), synthesis, spectra, peaks, calibration, regression (Eq. 6). Needs only an impact list.
millsound_module(acoustics PUBLIC Eigen3::Eigen TBB::tbb PkgConfig::FFTW3 PkgConfig::SNDFILE nlohmann_json::nlohmann_json)

# The direct method's kernel is compiled a second time for AVX2+FMA and picked at run time when the CPU has
# both, so the default portable (x86-64 baseline) build still runs it at full width.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/synthesis_direct_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
endif()
