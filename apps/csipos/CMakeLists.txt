# SPDX-License-Identifier: MIT
# Two executables behind one command: csipos (the front end, Torch-free) and csipos-model (train,
# predict, experiment), which csipos starts in its own place for those commands.
add_library(csipos_cli STATIC run_cli.cpp progress_bar.cpp scenario_options.cpp)
target_link_libraries(csipos_cli PUBLIC csipos::core csipos::sim CLI11::CLI11 fmt::fmt)
csipos_target_defaults(csipos_cli)

add_executable(csipos main.cpp provenance.cpp simulate.cpp sim_stats.cpp inspect.cpp features.cpp evaluate.cpp fuse.cpp
                      import.cpp match.cpp fusion_service.cpp export_nexmon.cpp)
target_link_libraries(csipos PRIVATE csipos_cli csipos::pipeline csipos::eval csipos::io csipos::dsp csipos::live
                                     csipos::live_mqtt csipos::live_http nlohmann_json::nlohmann_json)
csipos_target_defaults(csipos)

if(CSIPOS_WITH_TORCH)
  add_executable(csipos-model model_main.cpp train.cpp predict.cpp experiment.cpp agent.cpp)
  target_link_libraries(csipos-model PRIVATE csipos_cli csipos::experiment csipos::model csipos::live csipos::live_mqtt
                                             nlohmann_json::nlohmann_json)
  csipos_target_defaults(csipos-model)
  add_dependencies(csipos csipos-model)  # `csipos train` needs it beside csipos
endif()
