# SPDX-License-Identifier: MIT
# End-to-end checks at tiny sizes, through the CLI as a user runs it.
if(CSIPOS_BUILD_APPS)
  add_test(NAME cli_simulate_inspect
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_simulate_inspect_test.sh $<TARGET_FILE:csipos>)
  add_test(NAME cli_bad_input
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input_test.sh $<TARGET_FILE:csipos>)
  add_test(NAME h5py_reads_dataset
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/h5py_reads_dataset_test.sh $<TARGET_FILE:csipos>
                   ${PROJECT_SOURCE_DIR}/docs/dataset-format.md)
  set_tests_properties(cli_simulate_inspect cli_bad_input h5py_reads_dataset
                       PROPERTIES LABELS "integration;sim;io" TIMEOUT 300)
  add_test(NAME cli_features
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_features_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(cli_features PROPERTIES LABELS "integration;features" TIMEOUT 300)
  # The live map page in headless Chromium; exit 77 (skip) when mosquitto or chromium is absent.
  add_test(NAME live_map
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_map_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(live_map PROPERTIES LABELS "integration;live" TIMEOUT 300 SKIP_RETURN_CODE 77)
  if(CSIPOS_WITH_TORCH)  # train, predict and experiment run in csipos-model
  add_test(NAME cli_train_predict
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_train_predict_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(cli_train_predict PROPERTIES LABELS "integration;nn;torch" TIMEOUT 600)
  add_test(NAME cli_experiment_fuse
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_experiment_fuse_test.sh $<TARGET_FILE:csipos>)
  add_test(NAME cli_import_match
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_import_match_test.sh $<TARGET_FILE:csipos>
                   ${CSIPOS_FIXTURES_DIR})
  # Exit 77: the reference captures are absent (the script says so); ctest reports a skip.
  set_tests_properties(cli_import_match PROPERTIES LABELS "integration;io;torch" TIMEOUT 600
                       SKIP_RETURN_CODE 77)
  set_tests_properties(cli_experiment_fuse PROPERTIES LABELS "integration;fusion;eval;torch" TIMEOUT 600)
  # The live central processor over a real broker; exit 77 (skip) when mosquitto is absent.
  add_test(NAME live_fusion_service
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_fusion_service_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(live_fusion_service PROPERTIES LABELS "integration;live;torch" TIMEOUT 300 SKIP_RETURN_CODE 77)
  # Nexmon UDP frames -> two agents -> broker -> service, with an agent and the broker restarted.
  add_test(NAME live_agents
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_agents_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(live_agents PROPERTIES LABELS "integration;live;torch" TIMEOUT 400 SKIP_RETURN_CODE 77)
  add_test(NAME live_feitcsi
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_feitcsi_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(live_feitcsi PROPERTIES LABELS "integration;live;torch" TIMEOUT 400 SKIP_RETURN_CODE 77)
  add_test(NAME live_hardening
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_hardening_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(live_hardening PROPERTIES LABELS "integration;live;torch" TIMEOUT 300 SKIP_RETURN_CODE 77)
  # Every shell block of README.md and docs/*.md, run as written at test sizes (markers in the
  # Markdown skip what needs hardware or a site, with the reason printed).
  add_test(NAME doc_commands
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands_test.py $<TARGET_FILE:csipos> ${PROJECT_SOURCE_DIR})
  set_tests_properties(doc_commands PROPERTIES LABELS "integration;docs;live;torch" TIMEOUT 900)
  add_test(NAME cli_data_safety
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_data_safety_test.sh $<TARGET_FILE:csipos>)
  set_tests_properties(cli_data_safety PROPERTIES LABELS "integration;io;torch" TIMEOUT 600)
  endif()
endif()
