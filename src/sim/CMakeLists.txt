# SPDX-License-Identifier: MIT
csipos_add_module(sim
  SOURCES room.cpp image_source.cpp blocker.cpp frequency_response.cpp impairments.cpp
          trajectory.cpp scenario.cpp scenario_json.cpp channel_model.cpp campaign_paths.cpp
          channel_stats.cpp clusters.cpp
  DEPS csipos::core Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
