// SPDX-License-Identifier: MIT
#include "csipos/sim/campaign_paths.h"

#include "csipos/core/rng.h"

namespace csipos::sim {
namespace {

constexpr std::uint64_t train_path_stream = 11;
constexpr std::uint64_t test_path_stream = 12;
constexpr std::uint64_t holdout_stream = 13;

}  // namespace

campaign_paths plan_paths(const scenario& s, std::uint64_t seed, std::size_t num_train,
                          std::size_t num_test) {
  campaign_paths paths;
  rng train_engine(derive_seed(seed, train_path_stream));
  // The training kind is random-walk or uniform (validate checks it); each kind draws its
  // poses in one place.
  auto draw = [&s](const trajectory_config& cfg, std::size_t n, rng& engine) {
    return cfg.kind == trajectory_kind::uniform ? uniform_trajectory(s.area, n, cfg, engine)
                                                : random_walk_trajectory(s.area, n, cfg, engine);
  };
  const auto& test_cfg = s.test_trajectory;
  switch (test_cfg.kind) {
    case trajectory_kind::holdout: {
      // One recording; a random 20 % of it (here exactly num_test rows) is held out.
      const std::size_t total = num_train + num_test;
      auto walk = draw(s.train_trajectory, total, train_engine);
      rng pick(derive_seed(seed, holdout_stream));
      const auto test_rows = random_holdout(total, static_cast<double>(num_test) / static_cast<double>(total), pick);
      std::vector<bool> is_test(total, false);
      for (auto i : test_rows) is_test[i] = true;
      for (std::size_t i = 0; i < total; ++i) (is_test[i] ? paths.test : paths.train).push_back(walk[i]);
      return paths;
    }
    case trajectory_kind::vip:
    case trajectory_kind::rectangle: {
      paths.train = draw(s.train_trajectory, num_train, train_engine);
      const auto waypoints = test_cfg.kind == trajectory_kind::vip
                                 ? vip_waypoints(s.area, test_cfg.inset_m)
                                 : rectangle_waypoints(s.area, test_cfg.inset_m);
      paths.test = polyline_trajectory(waypoints, num_test, test_cfg);
      return paths;
    }
    case trajectory_kind::random_walk:
    case trajectory_kind::uniform: {
      paths.train = draw(s.train_trajectory, num_train, train_engine);
      rng test_engine(derive_seed(seed, test_path_stream));
      paths.test = draw(test_cfg, num_test, test_engine);
      return paths;
    }
  }
  return paths;
}

}  // namespace csipos::sim
