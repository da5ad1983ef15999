// SPDX-License-Identifier: MIT
// The robot's paths of a measurement campaign: the training walk and the test path of a
// scenario, drawn from the campaign's seed (docs/simulator.md). Writing them into dataset files
// is the pipeline's job (pipeline/campaign.h).
#pragma once

#include "csipos/sim/scenario.h"
#include "csipos/sim/trajectory.h"

#include <cstdint>
#include <vector>

namespace csipos::sim {

/// The robot poses of the training and the test campaign. For a holdout test trajectory both
/// come from one walk, of which a random 20 % (num_test rows) are the test rows.
struct campaign_paths {
  std::vector<pose> train, test;
};
campaign_paths plan_paths(const scenario& s, std::uint64_t seed, std::size_t num_train,
                          std::size_t num_test);

}  // namespace csipos::sim
