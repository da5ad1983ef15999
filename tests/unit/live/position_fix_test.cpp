// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/live/position_fix.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace csipos::live {
namespace {

using testing::ElementsAre;
using testing::HasSubstr;

tx_estimate estimate(double x, double y, double vx, double vy, double cxy = 0.0) {
  tx_estimate t;
  t.mean = {x, y};
  t.covariance = {vx, cxy, cxy, vy};
  return t;
}

aligned_set two_aps() {
  aligned_set s;
  s.device = "dev";
  s.sequence = 9;
  s.time_s = 12.5;
  device_report a, b;
  a.site = b.site = "lab";
  a.device = b.device = "dev";
  a.ap = "AP2";
  b.ap = "AP1";
  a.tx = {estimate(1.0, 2.0, 0.01, 0.04), estimate(1.2, 2.2, 0.04, 0.01)};
  b.tx = {estimate(0.8, 1.9, 0.02, 0.02)};
  s.reports = {a, b};
  return s;
}

// Eq. (Gaussianconflation) by hand: per axis, the inverse-variance weighted mean.
TEST(position_fix, gaussian_conflation_weights_each_map_by_its_inverse_variance) {
  const auto f = fuse_set(two_aps(), fusion::method::gaussian_conflation);
  const double wx = 1 / 0.01 + 1 / 0.04 + 1 / 0.02, wy = 1 / 0.04 + 1 / 0.01 + 1 / 0.02;
  EXPECT_NEAR(f.position[0], (1.0 / 0.01 + 1.2 / 0.04 + 0.8 / 0.02) / wx, 1e-12);
  EXPECT_NEAR(f.position[1], (2.0 / 0.04 + 2.2 / 0.01 + 1.9 / 0.02) / wy, 1e-12);
  EXPECT_NEAR(f.covariance[0], 1 / wx, 1e-15);
  EXPECT_NEAR(f.covariance[3], 1 / wy, 1e-15);
  EXPECT_EQ(f.covariance[1], 0.0);
  EXPECT_EQ(f.num_maps, 3);
  EXPECT_THAT(f.aps, ElementsAre("AP1", "AP2"));
  EXPECT_EQ(f.sequence, 9u);
  EXPECT_EQ(f.time_s, 12.5);
  EXPECT_EQ(f.position, f.fused);
  EXPECT_FALSE(f.tracked);
}

TEST(position_fix, averaging_is_the_mean_of_the_means) {
  const auto f = fuse_set(two_aps(), fusion::method::averaging);
  EXPECT_NEAR(f.position[0], 1.0, 1e-12);
  EXPECT_NEAR(f.position[1], (2.0 + 2.2 + 1.9) / 3, 1e-12);
  EXPECT_NEAR(f.covariance[0], (0.01 + 0.04 + 0.02) / 9, 1e-15);
}

fusion::fuse_context with_floor(double variance_floor_m2) {
  fusion::fuse_context c;
  c.variance_floor_m2 = variance_floor_m2;
  return c;
}

fusion::fuse_context on_grid(const grid::grid& g) {
  fusion::fuse_context c;
  c.grid = &g;
  return c;
}

// With diagonal covariances the full form equals the per-axis one; with correlated ones it
// keeps the correlation (two ridges crossing).
TEST(position_fix, full_covariance_conflation_keeps_the_correlation) {
  const auto diag = fuse_set(two_aps(), fusion::method::gaussian_conflation_full, with_floor(1e-12));
  const auto axis = fuse_set(two_aps(), fusion::method::gaussian_conflation, with_floor(1e-12));
  EXPECT_NEAR(diag.position[0], axis.position[0], 1e-9);
  EXPECT_NEAR(diag.position[1], axis.position[1], 1e-9);
  auto s = two_aps();
  s.reports[0].tx = {estimate(0.0, 0.0, 1.0, 1.0, 0.99)};   // a ridge along x = y through 0
  s.reports[1].tx = {estimate(2.0, 0.0, 1.0, 1.0, -0.99)};  // a ridge along x + y = 2
  const auto cross = fuse_set(s, fusion::method::gaussian_conflation_full, with_floor(1e-12));
  // (A1 + A2)^-1 A2 mu2 with A = C^-1: A1 + A2 = 2 I / (1 - rho^2), A2 mu2 = 2 (1, rho) / (1 - rho^2),
  // so x = (1, rho): next to where the ridges cross, (1, 1).
  EXPECT_NEAR(cross.position[0], 1.0, 1e-9);
  EXPECT_NEAR(cross.position[1], 0.99, 1e-9);
}

TEST(position_fix, refuses_mixed_dimensions) {
  auto s = two_aps();
  s.reports[1].dims = 3;
  EXPECT_THAT([&] { fuse_set(s, fusion::method::gaussian_conflation); },
              testing::ThrowsMessage<error>(HasSubstr("AP 'AP1' reports 3-D")));
}

TEST(position_fix, the_conflations_refuse_aps_on_different_grids_and_averaging_marks_them) {
  auto s = two_aps();
  s.reports[0].grid_id = 0x1111;
  s.reports[1].grid_id = 0x2222;
  for (const auto m : {fusion::method::gaussian_conflation, fusion::method::gaussian_conflation_full}) {
    EXPECT_THAT([&] { fuse_set(s, m); },
                testing::ThrowsMessage<error>(HasSubstr("APs 'AP1' and 'AP2' run networks on different grids (grid ids 0000000000002222 and "
                                                        "0000000000001111)")));
  }
  std::swap(s.reports[0], s.reports[1]);  // either arrival order: one reason, named in AP order
  EXPECT_THAT([&] { fuse_set(s, fusion::method::gaussian_conflation); },
              testing::ThrowsMessage<error>(HasSubstr("APs 'AP1' and 'AP2' run networks on different grids (grid ids 0000000000002222 and "
                                                      "0000000000001111)")));
  std::swap(s.reports[0], s.reports[1]);
  const auto averaged = fuse_set(s, fusion::method::averaging);
  EXPECT_EQ(averaged.num_maps, 3);
  EXPECT_TRUE(averaged.mixed_grids);  // said: another room's network would be averaged too
  s.reports[1].grid_id = 0;  // an agent before report version 2: no id to compare
  EXPECT_EQ(fuse_set(s, fusion::method::gaussian_conflation).num_maps, 3);
  EXPECT_FALSE(fuse_set(s, fusion::method::averaging).mixed_grids);
  s.reports[1].grid_id = 0x1111;
  EXPECT_FALSE(fuse_set(s, fusion::method::averaging).mixed_grids);
}

TEST(position_fix, the_message_is_versioned_json_on_the_device_topic) {
  auto f = fuse_set(two_aps(), fusion::method::gaussian_conflation);
  f.missing_aps = {"AP3"};
  const auto j = nlohmann::json::parse(encode_position(f));
  EXPECT_EQ(j["v"], 1);
  EXPECT_EQ(j["site"], "lab");
  EXPECT_EQ(j["device"], "dev");
  EXPECT_EQ(j["sequence"], 9);
  EXPECT_EQ(j["position"].size(), 2u);
  EXPECT_EQ(j["covariance"].size(), 4u);
  EXPECT_EQ(j["position"][0].get<double>(), f.position[0]);  // shortest round-trip doubles
  EXPECT_EQ(j["aps"], nlohmann::json({"AP1", "AP2"}));
  EXPECT_EQ(j["missing_aps"], nlohmann::json({"AP3"}));
  EXPECT_EQ(j["maps"], 3);
  EXPECT_EQ(position_topic("lab", "dev"), "csipos/v1/lab/positions/dev");
}

}  // namespace
// Probability conflation on the maps (Eq. probabilityconflation): the normalised product, its
// expected location by hand; a report without its map, or with another K, is an error naming it.
TEST(position_fix, probability_conflation_multiplies_the_maps) {
  const auto g = grid::make_irregular_grid({0, 0, 2, 0, 0, 1}, 2);
  auto set = two_aps();
  const std::vector<std::vector<float>> maps{{0.5f, 0.3f, 0.2f}, {0.2f, 0.3f, 0.5f}, {0.4f, 0.2f, 0.4f}};
  set.reports[0].tx[0].map = maps[0];
  set.reports[0].tx[1].map = maps[1];
  set.reports[1].tx[0].map = maps[2];
  std::array<double, 3> p{};
  double sum = 0;
  for (int k = 0; k < 3; ++k) sum += p[k] = double(maps[0][k]) * maps[1][k] * maps[2][k];
  const auto f = fuse_set(set, fusion::method::probability_conflation, on_grid(g));
  EXPECT_NEAR(f.position[0], 2 * p[1] / sum, 1e-6);
  EXPECT_NEAR(f.position[1], 1 * p[2] / sum, 1e-6);
  EXPECT_EQ(f.num_maps, 3);
  set.reports[1].tx[0].map.clear();
  EXPECT_THAT([&] { fuse_set(set, fusion::method::probability_conflation, on_grid(g)); },
              testing::ThrowsMessage<error>(HasSubstr("needs maps of 3 points; AP 'AP1' sent 0")));
  EXPECT_THAT([&] { fuse_set(set, fusion::method::probability_conflation); },
              testing::ThrowsMessage<error>(HasSubstr("needs the maps' grid")));
}

// NN fusion (section IV-C) live: the layer's weights applied to the maps stacked in its slot
// order, whatever order the reports came in; its residual covariance is the fix's. A packet
// without one of its maps is averaged (and says so); a map it has no slot for is left out.
TEST(position_fix, nn_fusion_stacks_the_maps_in_the_layers_slot_order) {
  const std::vector<double> grid_points{0, 0, 2, 0, 0, 1};
  nn_layer nn{.layer = fusion::linear_fusion::averaging(grid_points, 2, 3),
              .slots = {{.ap = "AP1", .tx = 0}, {.ap = "AP2", .tx = 0}, {.ap = "AP2", .tx = 1}},
              .residual_covariance = {0.01, 0.001, 0.001, 0.02}};
  // Different weights per slot, so a wrong order shows.
  std::vector<double> w(nn.layer.weights().begin(), nn.layer.weights().end());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] *= 1.0 + 0.1 * static_cast<double>(i);
  nn.layer = fusion::linear_fusion::from_weights(w, 2, 3, 3);
  auto set = two_aps();  // reports: AP2 (TX 0, 1), then AP1 (TX 0)
  set.reports[0].tx[1].tx = 1;
  const std::vector<std::vector<float>> maps{{0.5f, 0.3f, 0.2f}, {0.2f, 0.3f, 0.5f}, {0.4f, 0.2f, 0.4f}};
  set.reports[0].tx[0].map = maps[0];
  set.reports[0].tx[1].map = maps[1];
  set.reports[1].tx[0].map = maps[2];
  std::vector<float> stacked(maps[2]);  // AP1 TX 0, AP2 TX 0, AP2 TX 1
  stacked.insert(stacked.end(), maps[0].begin(), maps[0].end());
  stacked.insert(stacked.end(), maps[1].begin(), maps[1].end());
  std::vector<double> x(2);
  nn.layer.apply(stacked, x);
  const auto f = fuse_set(set, fusion::method::nn_fusion, nn.context(), nn.slots);
  EXPECT_EQ(f.rule, fusion::method::nn_fusion);
  EXPECT_EQ(f.position[0], x[0]);
  EXPECT_EQ(f.position[1], x[1]);
  EXPECT_THAT(std::vector<double>(f.covariance.begin(), f.covariance.begin() + 4), ElementsAre(0.01, 0.001, 0.001, 0.02));
  EXPECT_EQ(nlohmann::json::parse(encode_position(f))["rule"], "nn");
  std::swap(set.reports[0], set.reports[1]);
  EXPECT_EQ(fuse_set(set, fusion::method::nn_fusion, nn.context(), nn.slots).position, f.position);

  auto partial = set;
  partial.reports.pop_back();  // AP2 missing: AP1's one map, averaged
  const auto a = fuse_set(partial, fusion::method::nn_fusion, nn.context(), nn.slots);
  EXPECT_EQ(a.rule, fusion::method::averaging);
  EXPECT_EQ(a.position[0], 0.8);
  EXPECT_EQ(nlohmann::json::parse(encode_position(a))["rule"], "avg");
  auto extra = set;
  extra.reports[0].tx[0].tx = 3;  // AP1 TX 3: no slot
  const auto e = fuse_set(extra, fusion::method::nn_fusion, nn.context(), nn.slots);
  EXPECT_EQ(e.num_unused_maps, 1);
  EXPECT_EQ(e.num_maps, 2);
  EXPECT_THAT(e.aps, ElementsAre("AP2"));  // AP1's only map was left out
  EXPECT_EQ(e.rule, fusion::method::averaging);
  extra.reports[1].tx[0].map.resize(2);
  EXPECT_THAT([&] { fuse_set(extra, fusion::method::nn_fusion, nn.context(), nn.slots); },
              testing::ThrowsMessage<error>(HasSubstr("NN fusion needs maps of 3 points; AP 'AP2' sent 2")));
  EXPECT_THAT([&] { fuse_set(set, fusion::method::nn_fusion); },
              testing::ThrowsMessage<error>(HasSubstr("needs its trained layer")));
  auto strangers = set;  // no map of the layer's (AP, TX): an error that says what came and what was expected
  for (auto& r : strangers.reports) {
    for (auto& t : r.tx) t.tx = 5;
  }
  EXPECT_THAT([&] { fuse_set(strangers, fusion::method::nn_fusion, nn.context(), nn.slots); },
              testing::ThrowsMessage<error>(HasSubstr("maps (AP 'AP1', TX 5; AP 'AP2', TX 5; AP 'AP2', TX 5) are none of "
                                                      "the NN fusion layer's (AP 'AP1', TX 0; AP 'AP2', TX 0; AP 'AP2', TX 1)")));
}

}  // namespace csipos::live
