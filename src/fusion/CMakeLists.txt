# SPDX-License-Identifier: MIT
# Fusion is plain arithmetic on probability maps: no Torch (NN fusion's single linear layer is
# trained with its analytic gradient, linear_fusion.h). Across APs (fuse.h) and over time (the
# tracker, position_tracker.h), below both the live service and the experiment that use them.
csipos_add_module(fusion
  SOURCES averaging.cpp probability_conflation.cpp gaussian_conflation.cpp linear_fusion.cpp
          method.cpp transfer.cpp fuse.cpp position_tracker.cpp rule_calibration.cpp
  DEPS csipos::core csipos::grid csipos::eval
  PRIVATE_DEPS Eigen3::Eigen)
