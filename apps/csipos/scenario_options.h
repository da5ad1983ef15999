// SPDX-License-Identifier: MIT
// --scenario NAME / --config FILE, shared by the commands that take a scenario.
#pragma once

#include "csipos/sim/scenario.h"

#include <CLI/CLI.hpp>

#include <string>

namespace csipos::app {

struct scenario_options {
  std::string name;
  std::string config_path;

  void add_to(CLI::App& command);
  /// The preset, or the JSON file (which may itself start from a preset), validated.
  sim::scenario load() const;
};

}  // namespace csipos::app
