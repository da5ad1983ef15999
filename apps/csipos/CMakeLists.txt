# SPDX-License-Identifier: MIT
add_executable(csipos main.cpp progress_bar.cpp scenario_options.cpp simulate.cpp sim_stats.cpp
                      inspect.cpp features.cpp train.cpp predict.cpp evaluate.cpp fuse.cpp experiment.cpp import.cpp match.cpp)
target_link_libraries(csipos PRIVATE csipos::eval csipos::sim csipos::features csipos::io csipos::dsp nlohmann_json::nlohmann_json CLI11::CLI11)
csipos_target_defaults(csipos)
