# SPDX-License-Identifier: MIT
# One static library per pipeline stage; DEPS are each module's dependency contract.
csipos_add_module(core
  SOURCES core/check.cpp core/rng.cpp core/ofdm_numerology.cpp
  DEPS fmt::fmt)

csipos_add_module(dsp
  SOURCES dsp/dft_fftw.cpp dsp/dft_reference.cpp dsp/complex_matrix.cpp dsp/snr_estimate.cpp
  DEPS csipos::core
  PRIVATE_DEPS PkgConfig::FFTW3F Eigen3::Eigen)

add_subdirectory(io)
add_subdirectory(sim)
