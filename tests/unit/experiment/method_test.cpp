// SPDX-License-Identifier: MIT
// A results row is a value; its name is rendered from it. These are the names the tables, the
// JSON and docs/results.md show, so they are pinned here.
#include "csipos/core/error.h"
#include "csipos/experiment/experiment.h"
#include "csipos/experiment/method.h"
#include "csipos/experiment/paper_figures.h"

#include "csipos/core/fields.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace csipos::experiment {
namespace {

pipeline::feature_selection at(std::optional<std::string> ap, std::optional<int> tx,
                               features::feature_type type = features::feature_type::autocorr) {
  pipeline::feature_selection s;
  s.features.type = type;
  s.ap = ap;
  s.tx = tx;
  return s;
}

TEST(method, every_suite_name_round_trips_and_an_unknown_one_is_named) {
  for (const auto s : all_suites) EXPECT_EQ(suite_from_string(to_string(s)), s);
  EXPECT_THAT([] { suite_from_string("multipoint"); },
              testing::ThrowsMessage<error>(testing::AllOf(testing::HasSubstr("'multipoint'"),
                                                           testing::HasSubstr("multi-point-multi-antenna"))));
}

TEST(method, paper_expands_to_every_suite_and_skips_what_the_data_lacks) {
  experiment_config c;
  set_suites(c, {"compare", "paper"});
  EXPECT_TRUE(c.skip_unsupported);
  ASSERT_EQ(c.suites.size(), all_suites.size());
  EXPECT_EQ(c.suites.front(), suite::compare);  // named first, then the rest once each
  set_suites(c, {"grid-sweep", "grid-sweep"});
  EXPECT_FALSE(c.skip_unsupported);
  EXPECT_EQ(c.suites, std::vector<suite>{suite::grid_sweep});
}

TEST(experiment_config, config_json_reads_back_into_the_same_configuration) {
  experiment_config a;
  a.suites = {suite::grid_sweep, suite::multi_point};
  a.skip_unsupported = false;
  a.sweep_counts = {3, 5};
  a.invariant_extra = false;
  a.threads = 1;
  a.base.input.features.compact = false;
  a.base.input.features.delay = features::delay_method::ifft;
  a.base.network.hidden = {8, 8, 8, 8, 8};
  a.base.training.epochs = 3;
  a.base.grid.counts = {7};
  a.base.targets.outside = grid::outside_policy::reject;
  a.base.augmentation.enabled = true;
  nlohmann::ordered_json j;
  json_field_writer w(j);
  visit_fields(w, a);
  EXPECT_EQ(j["suites"][0], "grid-sweep");
  EXPECT_FALSE(j.contains("ap"));  // set per method, so not part of the configuration
  experiment_config b;
  json_field_reader r(j, "config.json");
  visit_fields(r, b);
  EXPECT_EQ(b, a);
  validate(b);
  b.sweep_counts = {1};
  EXPECT_THAT([&] { validate(b); },
              testing::ThrowsMessage<error>(testing::HasSubstr("experiment_config::sweep_counts[0] = 1; must be >= 2")));
}

TEST(method, labels_of_networks) {
  method m{.suite = suite::multi_point_multi_antenna, .what = method::kind::single_network, .inputs = {at("AP2", 0)}};
  EXPECT_EQ(label(m, 2), "1 NN, AP2 TX1");
  m.inputs = {at("AP1", std::nullopt)};
  EXPECT_EQ(label(m, 2), "1 NN, AP1");
  m.inputs = {at("hall", 1)};  // a capture's AP by its own name
  EXPECT_EQ(label(m, 2), "1 NN, hall TX2");
  m.what = method::kind::stacked_network;
  EXPECT_EQ(label(m, 2), "1 NN, stacked features");
  EXPECT_FALSE(beyond_paper(m));
  m.inputs = {at(std::nullopt, std::nullopt, features::feature_type::autocorr_freq)};
  EXPECT_EQ(label(m, 2), "1 NN, stacked features [offset-invariant features]");
  EXPECT_TRUE(beyond_paper(m));
}

TEST(method, labels_of_fusions_and_their_variants) {
  method m{.suite = suite::multi_point, .what = method::kind::fused, .inputs = {at("AP1", 0), at("AP2", 0)},
           .rule = fusion::method::probability_conflation};
  EXPECT_EQ(label(m, 2), "2 NN, prob. conflation");
  EXPECT_FALSE(beyond_paper(m));
  m.temperature = 2.0;
  m.refine = 4;
  EXPECT_EQ(label(m, 2), "2 NN, prob. conflation, tempered T = 2, maps refined x4");
  EXPECT_TRUE(beyond_paper(m));
  m.temperature = 1.0;
  m.refine = 1;
  m.rule = fusion::method::gaussian_conflation_full;
  EXPECT_TRUE(beyond_paper(m));
}

TEST(method, labels_of_the_compare_and_grid_sweep_suites) {
  method m{.suite = suite::compare, .inputs = {at("AP1", std::nullopt, features::feature_type::beamspace)},
           .output = nn::output_kind::coords};
  EXPECT_EQ(label(m, 2), "conventional features, coordinates");
  m.inputs = {at("AP1", std::nullopt)};
  m.output = nn::output_kind::probmap;
  EXPECT_EQ(label(m, 2), "our features, probability map");
  m.suite = suite::grid_sweep;
  m.grid_count = 12;
  EXPECT_EQ(label(m, 2), "K = 12 (144 points)");
  EXPECT_EQ(label(m, 3), "K = 12 (1728 points)");
}

// The paper states three figures in its text, all for the two-AP, two-TX suite (§V-D); each
// belongs to that row on the paper's features and rules, and to no variant beyond the paper.
TEST(method, the_papers_stated_figures_belong_to_their_rows_only) {
  const auto mp = suite::multi_point_multi_antenna;
  const method ap2_tx1{.suite = mp, .inputs = {at("AP2", 0)}};
  const method stacked{.suite = mp, .what = method::kind::stacked_network, .inputs = {at(std::nullopt, std::nullopt)}};
  const method gauss{.suite = mp, .what = method::kind::fused, .inputs = {at("AP1", 0), at("AP1", 1), at("AP2", 0), at("AP2", 1)},
                     .rule = fusion::method::gaussian_conflation};
  EXPECT_DOUBLE_EQ(paper_figure_of(ap2_tx1).value().mean_cm, 11.0);
  EXPECT_DOUBLE_EQ(paper_figure_of(stacked).value().mean_cm, 4.9);
  EXPECT_DOUBLE_EQ(paper_figure_of(gauss).value().mean_cm, 3.7);
  auto tempered = gauss, tracked = gauss, invariant = gauss, prob = gauss, other_suite = ap2_tx1, ap1 = ap2_tx1;
  tempered.temperature = 2.0;
  tracked.tracked = true;
  for (auto& in : invariant.inputs) in.features.type = features::feature_type::autocorr_freq;
  prob.rule = fusion::method::probability_conflation;
  other_suite.suite = suite::multi_point;
  ap1.inputs = {at("AP1", 0)};
  for (const auto& m : {tempered, tracked, invariant, prob, other_suite, ap1}) EXPECT_FALSE(paper_figure_of(m)) << label(m, 2);
}

}  // namespace
}  // namespace csipos::experiment
