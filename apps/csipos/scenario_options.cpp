// SPDX-License-Identifier: MIT
#include "scenario_options.h"

#include "commands.h"

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <fstream>
#include <sstream>

namespace csipos::app {

void scenario_options::add_to(CLI::App& command) {
  command.add_option("--scenario", name,
                     fmt::format("built-in scenario: {}", fmt::join(sim::preset_names(), ", ")));
  command.add_option("--config", config_path,
                     "scenario JSON file (see docs/simulator.md); may start from a preset "
                     "with \"preset\": NAME");
}

sim::scenario scenario_options::load() const {
  if (name.empty() && config_path.empty()) raise("give --scenario NAME or --config FILE");
  sim::scenario s;
  if (!config_path.empty()) {
    std::ifstream in(config_path);
    if (!in) raise("cannot read '{}': no such file or not readable", config_path);
    std::stringstream text;
    text << in.rdbuf();
    s = sim::scenario_from_json(text.str(), config_path);
    if (!name.empty() && name != s.name) {
      usage("--scenario {} and --config '{}' (scenario '{}') disagree; give one", name,
            config_path, s.name);
    }
  } else {
    s = sim::preset(name);
  }
  try {
    sim::validate(s);
  } catch (const error& e) {
    raise("{}: {}", config_path.empty() ? name : config_path, e.what());
  }
  return s;
}

}  // namespace csipos::app
