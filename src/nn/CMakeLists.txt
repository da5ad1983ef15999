# SPDX-License-Identifier: MIT
# Torch is a PRIVATE dependency: its headers appear only in this folder (torch_support_impl.h).
find_package(Torch REQUIRED)
find_package(OpenMP REQUIRED)
csipos_add_module(nn
  SOURCES network.cpp model.cpp dense_network.cpp
  DEPS csipos::core
  PRIVATE_DEPS csipos::dsp OpenMP::OpenMP_CXX ${TORCH_LIBRARIES})
# Torch's headers trip our warning flags; they are not our code.
target_compile_options(csipos_nn PRIVATE -Wno-conversion -Wno-shadow -Wno-pedantic -Wno-unused-parameter)
