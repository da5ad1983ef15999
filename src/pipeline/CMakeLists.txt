# SPDX-License-Identifier: MIT
# The Torch-free pipeline: datasets -> features (streamed), grids from a spec, training-time
# augmentation, fusion of prediction files, simulated campaigns written to dataset files.
find_package(OpenMP REQUIRED)
csipos_add_module(pipeline
  SOURCES feature_stream.cpp grid_spec.cpp augmentation.cpp augmented_features.cpp
          prediction_fusion.cpp fusion_calibration_file.cpp campaign.cpp campaign_rows.cpp
  DEPS csipos::core csipos::io csipos::sim csipos::features csipos::grid csipos::fusion
  PRIVATE_DEPS OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
