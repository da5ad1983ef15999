# SPDX-License-Identifier: MIT
# Metrics of positioning error (section V): Torch-free.
csipos_add_module(eval
  SOURCES metrics.cpp coverage.cpp variance_calibration.cpp
  DEPS csipos::core)
