# SPDX-License-Identifier: MIT
# Fusion is plain arithmetic on probability maps: no Torch (NN fusion's single linear layer is
# trained with its analytic gradient, linear_fusion.h).
csipos_add_module(fusion
  SOURCES averaging.cpp probability_conflation.cpp gaussian_conflation.cpp linear_fusion.cpp
          transfer.cpp fuse_sample.cpp
  DEPS csipos::core csipos::grid)
