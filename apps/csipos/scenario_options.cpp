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
  command.add_option("--bandwidth-mhz", bandwidth_mhz, "override the scenario's bandwidth: 20, 40, 80 or 160");
  command.add_option("--format", format, "override the scenario's OFDM format: vht (802.11ac) or he (802.11ax, 4x the tones)");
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
  if (bandwidth_mhz != 0.0) s.bandwidth_hz = bandwidth_mhz * 1e6;
  if (!format.empty()) {
    try {
      s.format = sim::ofdm_format_from_string(format);
    } catch (const error& e) {
      usage("--format: {}", e.what());
    }
  }
  try {
    sim::validate(s);
  } catch (const error& e) {
    raise("{}: {}", config_path.empty() ? name : config_path, e.what());
  }
  return s;
}

}  // namespace csipos::app
