# SPDX-License-Identifier: MIT
csipos_add_test(test_core
  SOURCES core/rng_test.cpp core/ofdm_numerology_test.cpp core/check_test.cpp core/fields_test.cpp
          core/half_test.cpp core/partial_files_test.cpp
  DEPS csipos::core csipos::nn nlohmann_json::nlohmann_json LABELS core)
csipos_add_test(test_dsp
  SOURCES dsp/dft_test.cpp dsp/pseudo_inverse_test.cpp dsp/partial_dft_inverse_test.cpp dsp/snr_estimate_test.cpp
  DEPS csipos::dsp LABELS dsp)
csipos_add_test(test_io
  SOURCES io/dataset_test.cpp io/dataset_reader_rejects_test.cpp io/dataset_test_support.cpp
          io/feature_file_test.cpp io/point_file_test.cpp io/fusion_weights_file_test.cpp io/staged_directory_test.cpp io/golden_support.cpp
          io/fingerprint_test.cpp
  DEPS csipos::io csipos::hdf5 LABELS io)
target_include_directories(test_io PRIVATE ${HDF5_INCLUDE_DIRS})
csipos_add_test(test_capture
  SOURCES capture/nexmon_test.cpp capture/nexmon_encode_test.cpp capture/nexmon_grouper_test.cpp capture/intel5300_test.cpp
          capture/esp32_test.cpp capture/feitcsi_test.cpp capture/picoscenes_test.cpp capture/format_guess_test.cpp capture/alignment_match_test.cpp capture/wrapping_clock_test.cpp io/golden_support.cpp io/dataset_test_support.cpp
  DEPS csipos::capture csipos::io csipos::hdf5 LABELS capture)
target_include_directories(test_capture PRIVATE ${HDF5_INCLUDE_DIRS})
csipos_add_test(test_sim
  SOURCES sim/image_source_test.cpp sim/frequency_response_test.cpp sim/impairments_test.cpp
          sim/trajectory_test.cpp sim/scenario_test.cpp
          sim/clusters_test.cpp
  DEPS csipos::sim csipos::io LABELS sim)
csipos_add_test(test_features
  SOURCES features/autocorrelation_test.cpp features/delay_transform_test.cpp
          features/features_test.cpp
  DEPS csipos::features LABELS features)
csipos_add_test(test_grid
  SOURCES grid/targets_test.cpp grid/refine_test.cpp grid/grid_fingerprint_test.cpp
  DEPS csipos::grid glpk LABELS grid)
if(CSIPOS_WITH_TORCH)
  find_package(Torch REQUIRED)
  csipos_add_test(test_nn
    SOURCES nn/model_test.cpp
    DEPS csipos::nn_torch ${TORCH_LIBRARIES} LABELS "nn;torch")
  target_include_directories(test_nn PRIVATE ${PROJECT_SOURCE_DIR}/src)
  # The agent class with trained (tiny) networks: the training needs LibTorch, the agent does not.
  csipos_add_test(test_live_agent SOURCES live/agent_test.cpp
    DEPS csipos::live_agent csipos::model_torch csipos::sim LABELS "live;torch")
  csipos_add_test(test_model SOURCES model/locator_test.cpp model/checkpoint_test.cpp model/calibration_test.cpp
    model/held_back_rows_test.cpp
    DEPS csipos::model_torch csipos::sim csipos::io csipos::hdf5 LABELS "model;torch")
  target_include_directories(test_model PRIVATE ${HDF5_INCLUDE_DIRS})
  csipos_add_test(test_experiment SOURCES experiment/method_test.cpp experiment/campaign_study_test.cpp
    DEPS csipos::experiment LABELS "experiment;torch")
  target_compile_options(test_nn PRIVATE -Wno-conversion -Wno-shadow -Wno-pedantic -Wno-unused-parameter)
endif()
csipos_add_test(test_eval SOURCES eval/metrics_test.cpp eval/coverage_test.cpp eval/variance_calibration_test.cpp DEPS csipos::eval LABELS eval)
csipos_add_test(test_pipeline SOURCES pipeline/augmentation_test.cpp pipeline/campaign_test.cpp
          pipeline/feature_stream_test.cpp pipeline/fusion_calibration_file_test.cpp io/dataset_test_support.cpp
  DEPS csipos::pipeline csipos::hdf5 LABELS pipeline)
csipos_add_test(test_fusion
  SOURCES fusion/fusion_test.cpp fusion/position_tracker_test.cpp
  DEPS csipos::fusion LABELS fusion)
csipos_add_test(test_live
  SOURCES live/report_message_test.cpp live/report_aligner_test.cpp live/position_fix_test.cpp live/fusion_service_test.cpp
  DEPS csipos::live nlohmann_json::nlohmann_json LABELS live)
