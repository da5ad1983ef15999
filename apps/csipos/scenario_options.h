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
  /// Overrides of the scenario's channel: --bandwidth-mhz 20|40|80|160, --format vht|he.
  double bandwidth_mhz = 0.0;
  std::string format;

  void add_to(CLI::App& command);
  /// The preset, or the JSON file (which may itself start from a preset), validated.
  sim::scenario load() const;
};

}  // namespace csipos::app
