# acoustics/: AE model (Eqs. 1-3), synthesis, spectra, peaks, calibration, regression (Eq. 6). Needs only an impact list.
millsound_module(acoustics PUBLIC Eigen3::Eigen TBB::tbb PkgConfig::FFTW3 PkgConfig::SNDFILE nlohmann_json::nlohmann_json)
