# SPDX-License-Identifier: MIT
# The experiment runner of section V and its report (results.json, results.md, plots).
csipos_add_module(experiment
  SOURCES method.cpp paper_figures.cpp campaign_study.cpp experiment.cpp report.cpp
  DEPS csipos::model_torch csipos::eval
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
