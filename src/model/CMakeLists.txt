# SPDX-License-Identifier: MIT
# Models: training, prediction, checkpoints and the deployed locator - with nn, the only floor
# that runs LibTorch (through nn's Torch-free headers).
find_package(OpenMP REQUIRED)
csipos_add_module(model
  SOURCES training.cpp prediction.cpp checkpoint.cpp locator.cpp
  DEPS csipos::pipeline csipos::nn
  PRIVATE_DEPS nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
