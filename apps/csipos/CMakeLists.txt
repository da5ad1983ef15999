# SPDX-License-Identifier: MIT
# One command, six executables: csipos, the launcher, which starts in its own place the one that
# runs the command: csipos-batch (the batch commands on datasets), csipos-model (LibTorch),
# csipos-capture (libpcap), csipos-agent (MQTT), csipos-live (MQTT, HTTP). Each process then maps
# only the libraries its command uses (docs/architecture.md).
add_library(csipos_cli STATIC run_cli.cpp progress_bar.cpp scenario_options.cpp)
target_link_libraries(csipos_cli PUBLIC csipos::core csipos::sim CLI11::CLI11 fmt::fmt)
csipos_target_defaults(csipos_cli)

# libc alone: --as-needed drops the libstdc++ and libm the C++ driver names, which it never calls.
add_executable(csipos launcher.cpp)
target_link_options(csipos PRIVATE -Wl,--as-needed)
csipos_target_defaults(csipos)

add_executable(csipos-batch batch_main.cpp provenance.cpp simulate.cpp sim_stats.cpp inspect.cpp features.cpp feature_options.cpp evaluate.cpp fuse.cpp)
target_link_libraries(csipos-batch PRIVATE csipos_cli csipos::pipeline csipos::eval csipos::io csipos::dsp
                                     nlohmann_json::nlohmann_json)
csipos_target_defaults(csipos-batch)

add_executable(csipos-capture capture_main.cpp import.cpp match.cpp export_nexmon.cpp)
target_link_libraries(csipos-capture PRIVATE csipos_cli csipos::capture csipos::io nlohmann_json::nlohmann_json)
csipos_target_defaults(csipos-capture)

add_executable(csipos-agent agent_main.cpp agent.cpp)
target_link_libraries(csipos-agent PRIVATE csipos_cli csipos::live_agent csipos::capture csipos::live csipos::live_mqtt)
csipos_target_defaults(csipos-agent)

add_executable(csipos-live live_main.cpp fusion_service.cpp)
target_link_libraries(csipos-live PRIVATE csipos_cli csipos::pipeline csipos::io csipos::live csipos::live_mqtt csipos::live_http
                                          nlohmann_json::nlohmann_json)
csipos_target_defaults(csipos-live)
add_dependencies(csipos csipos-batch csipos-capture csipos-agent csipos-live)  # what it starts, beside it

if(CSIPOS_WITH_TORCH)
  add_executable(csipos-model model_main.cpp train.cpp predict.cpp experiment.cpp upgrade_model.cpp feature_options.cpp)
  target_link_libraries(csipos-model PRIVATE csipos_cli csipos::experiment csipos::model_torch nlohmann_json::nlohmann_json)
  csipos_target_defaults(csipos-model)
  add_dependencies(csipos csipos-model)  # `csipos train` needs it beside csipos
endif()
