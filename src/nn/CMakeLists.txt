# SPDX-License-Identifier: MIT
# The networks of section III-B. nn itself is Torch-free: their configurations and the folded
# inference form (dense_network.h) that the deployed path runs. nn_torch trains and saves them
# with LibTorch: a PRIVATE dependency, whose headers appear only in this folder
# (torch_support_impl.h).
find_package(OpenMP REQUIRED)
csipos_add_module(nn
  SOURCES config.cpp dense_network.cpp precision.cpp
  DEPS csipos::core
  PRIVATE_DEPS csipos::dsp OpenMP::OpenMP_CXX)

if(NOT CSIPOS_WITH_TORCH)
  return()
endif()
find_package(Torch REQUIRED)
csipos_add_module(nn_torch
  SOURCES network.cpp model.cpp
  DEPS csipos::core csipos::nn
  PRIVATE_DEPS csipos::dsp OpenMP::OpenMP_CXX ${TORCH_LIBRARIES})
# Torch's headers trip our warning flags; they are not our code.
target_compile_options(csipos_nn_torch PRIVATE -Wno-conversion -Wno-shadow -Wno-pedantic -Wno-unused-parameter)
