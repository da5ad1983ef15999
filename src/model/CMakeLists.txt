# SPDX-License-Identifier: MIT
# Models. csipos::model is Torch-free: a model's spec and card, the checkpoint's metadata, the
# deployed form read from a checkpoint (inference_model.h) and the locator that runs it.
# csipos::model_torch trains, predicts and saves with LibTorch (through nn_torch).
find_package(OpenMP REQUIRED)
csipos_add_module(model
  SOURCES model_card.cpp held_back_rows.cpp checkpoint_metadata.cpp inference_model.cpp locator.cpp
  DEPS csipos::pipeline csipos::nn csipos::eval
  PRIVATE_DEPS csipos::io nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
if(CSIPOS_WITH_TORCH)
  csipos_add_module(model_torch
    SOURCES training.cpp prediction.cpp checkpoint.cpp
    DEPS csipos::model csipos::nn_torch
    PRIVATE_DEPS csipos::io nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
endif()
