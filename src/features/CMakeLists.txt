# SPDX-License-Identifier: MIT
csipos_add_module(features
  SOURCES feature_config.cpp delay_transform.cpp autocorrelation.cpp beamspace.cpp
          feature_vector.cpp extractor.cpp
  DEPS csipos::core csipos::dsp Threads::Threads)
