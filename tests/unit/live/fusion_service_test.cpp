// SPDX-License-Identifier: MIT
// The fusion service as a class, on its own clock and with a fake publisher: alignment across
// APs, the wait for missing APs, late and duplicate reports, a full queue, partitions, rejects by
// reason, an outage that stops the aligner's clock, the tracker and the flush at shutdown. Each
// case runs in well under a millisecond of its own time: the times are the test's.
#include "csipos/core/error.h"
#include "csipos/grid/grid_fingerprint.h"
#include "csipos/live/fusion_service.h"
#include "csipos/live/report_message.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace csipos::live {
namespace {

using testing::ElementsAre;
using testing::HasSubstr;

struct recorded : position_publisher {
  std::vector<position_fix> fixes;
  std::vector<std::string> messages;
  void publish(const position_fix& fix, const std::string& message) override {
    fixes.push_back(fix);
    messages.push_back(message);
  }
};

device_report report(const std::string& ap, const std::string& device, std::uint32_t sequence, double x, double y,
                     double time_s = 100.0) {
  device_report r;
  r.site = "lab";
  r.ap = ap;
  r.device = device;
  r.sequence = sequence;
  r.time_s = time_s;
  r.tx = {tx_estimate{.tx = 0, .mean = {x, y}, .covariance = {0.01, 0.0, 0.0, 0.04}, .map = {}}};
  return r;
}

// Delivers `r` as the broker would: its topic and its wire bytes.
void deliver(fusion_service& s, const device_report& r, double at_s) {
  const auto bytes = encode_report(r);
  s.receive(report_topic(r.site, r.ap, r.device), bytes, at_s);
}

fusion_service_config two_aps(double wait_s = 0.05) {
  fusion_service_config c;
  c.site = "lab";
  c.align.aps = {"AP1", "AP2"};
  c.align.wait_s = wait_s;
  c.no_track = true;
  return c;
}

TEST(fusion_service, fuses_a_packet_once_every_ap_reported_as_fuse_set_does) {
  recorded out;
  fusion_service s(two_aps(), {}, {}, out);
  const auto a = report("AP1", "dev", 7, 1.0, 2.0), b = report("AP2", "dev", 7, 1.2, 2.4);
  deliver(s, a, 10.0);
  EXPECT_EQ(s.step(10.001), 0u);  // AP2 still to come, within the wait
  deliver(s, b, 10.002);
  EXPECT_EQ(s.step(10.003), 1u);
  ASSERT_EQ(out.fixes.size(), 1u);
  aligned_set set{.device = "dev", .sequence = 7, .time_s = 100.0, .first_arrival_s = 10.0, .reports = {a, b}, .missing_aps = {}};
  const auto direct = fuse_set(set, fusion::method::gaussian_conflation);
  EXPECT_EQ(out.fixes[0].position, direct.position);
  EXPECT_THAT(out.fixes[0].aps, ElementsAre("AP1", "AP2"));
  EXPECT_EQ(nlohmann::json::parse(out.messages[0])["sequence"], 7);
  const auto c = s.counters();
  EXPECT_EQ(c.aligner.complete_sets, 1u);
  EXPECT_EQ(c.published, 1u);
  EXPECT_EQ(c.decoded, 2u);
}

// A rule calibration fitted on AP1 and AP2's networks: a fix of both, from calibrated reports, has
// its covariance scaled and states the calibrated ellipses; a fix missing AP2, or of raw reports,
// keeps the fused covariance and says so; tracked fixes state the tracker's.
TEST(fusion_service, the_rule_calibration_applies_to_the_fixes_it_was_fitted_on) {
  fusion::rule_calibration c;
  c.rule = fusion::method::gaussian_conflation;
  c.receivers = {{.ap = "AP2", .tx = 0}, {.ap = "AP1", .tx = 0}};
  c.calibration = {.variance_scale = 2.0, .level_scales = {1.0, 3.0, 5.0}, .num_rows = 100, .raw_covered = {0.3, 0.6, 0.7},
                   .gaussian_covered = {0.5, 0.85, 0.9}, .calibrated_covered = {0.5, 0.9, 0.95}};
  recorded out;
  fusion_service s(two_aps(0.05), {}, {}, out, c);
  auto a = report("AP1", "dev", 1, 1.0, 2.0), b = report("AP2", "dev", 1, 1.2, 2.4);
  a.calibrated = b.calibrated = true;
  deliver(s, a, 10.0);
  deliver(s, b, 10.001);
  ASSERT_EQ(s.step(10.002), 1u);
  aligned_set set{.device = "dev", .sequence = 1, .time_s = 100.0, .first_arrival_s = 10.0, .reports = {a, b}, .missing_aps = {}};
  const auto fused = fuse_set(set, fusion::method::gaussian_conflation);
  EXPECT_TRUE(fused.inputs_calibrated);
  const auto& fix = out.fixes.at(0);
  EXPECT_EQ(fix.covariance_kind, fix_covariance::calibrated);
  for (int k : {0, 3}) EXPECT_DOUBLE_EQ(fix.covariance[k], 2.0 * fused.covariance[k]);  // 0.005 and 0.02: above the 1 mm^2 floor
  EXPECT_THAT(fix.ellipse_scales, ElementsAre(0.5, 1.5, 2.5));
  const auto message = nlohmann::json::parse(out.messages.at(0));
  EXPECT_EQ(message["covariance_kind"], "calibrated");
  EXPECT_EQ(message["inputs_calibrated"], true);
  EXPECT_EQ(message["ellipse_scales"], nlohmann::json::array({0.5, 1.5, 2.5}));
  EXPECT_EQ(message["ellipse_levels"], nlohmann::json::array({0.5, 0.9, 0.95}));

  // AP2 missing: not the receivers it was fitted on. Raw reports: not the inputs.
  a.sequence = 2;
  deliver(s, a, 10.1);
  ASSERT_EQ(s.step(10.2), 1u);
  EXPECT_EQ(out.fixes.at(1).covariance_kind, fix_covariance::fused);
  EXPECT_THAT(out.fixes.at(1).ellipse_scales, ElementsAre(1.0, 1.0, 1.0));
  a.sequence = b.sequence = 3;
  a.calibrated = b.calibrated = false;
  deliver(s, a, 10.3);
  deliver(s, b, 10.301);
  ASSERT_EQ(s.step(10.302), 1u);
  EXPECT_EQ(out.fixes.at(2).covariance_kind, fix_covariance::fused);
  EXPECT_FALSE(out.fixes.at(2).inputs_calibrated);
  const auto counters = s.counters();
  EXPECT_EQ(counters.calibrated, 1u);
  EXPECT_EQ(counters.uncalibrated.at("other receivers than it was fitted on"), 1u);
  EXPECT_EQ(counters.uncalibrated.at("reports of uncalibrated networks"), 1u);
  EXPECT_THAT(summary(counters), HasSubstr("1 covariances calibrated, 2 not (other receivers than it was fitted on: 1"));

  // Tracked: the first fix starts the track (the calibrated covariance), the next is the tracker's.
  auto tracked_config = two_aps(0.05);
  tracked_config.no_track = false;
  recorded tracked_out;
  fusion_service t(tracked_config, {}, {}, tracked_out, c);
  for (std::uint32_t k = 1; k <= 2; ++k) {
    a.sequence = b.sequence = k;
    a.calibrated = b.calibrated = true;
    a.time_s = b.time_s = 100.0 + 0.1 * k;
    deliver(t, a, 10.0 + k);
    deliver(t, b, 10.0 + k + 0.001);
    t.step(10.0 + k + 0.002);
  }
  ASSERT_EQ(tracked_out.fixes.size(), 2u);
  EXPECT_EQ(tracked_out.fixes[1].covariance_kind, fix_covariance::tracked);
  EXPECT_THAT(tracked_out.fixes[1].ellipse_scales, ElementsAre(1.0, 1.0, 1.0));

  // A calibration of another rule is refused.
  c.rule = fusion::method::averaging;
  EXPECT_THAT([&] { fusion_service bad(two_aps(), {}, {}, out, c); },
              testing::ThrowsMessage<error>(HasSubstr("the calibration is of averaging (avg); the service fuses with Gaussian conflation")));
}

TEST(fusion_service, a_packet_missing_an_ap_waits_wait_s_then_goes_on_without_it) {
  recorded out;
  fusion_service s(two_aps(0.05), {}, {}, out);
  deliver(s, report("AP1", "dev", 1, 1.0, 2.0), 10.0);
  EXPECT_EQ(s.step(10.049), 0u);
  EXPECT_EQ(s.step(10.051), 1u);
  ASSERT_EQ(out.fixes.size(), 1u);
  EXPECT_THAT(out.fixes[0].missing_aps, ElementsAre("AP2"));
  EXPECT_EQ(out.fixes[0].position[0], 1.0);
  // AP2's report of that packet, after it went on: late, not fused again.
  deliver(s, report("AP2", "dev", 1, 1.2, 2.4), 10.06);
  EXPECT_EQ(s.step(10.2), 0u);
  EXPECT_EQ(s.counters().aligner.late, 1u);
  EXPECT_EQ(s.counters().aligner.partial_sets, 1u);
}

TEST(fusion_service, a_second_report_of_one_ap_is_a_duplicate) {
  recorded out;
  fusion_service s(two_aps(), {}, {}, out);
  deliver(s, report("AP1", "dev", 3, 1.0, 2.0), 10.0);
  deliver(s, report("AP1", "dev", 3, 1.0, 2.0), 10.001);  // QoS 1 redelivers
  deliver(s, report("AP2", "dev", 3, 1.2, 2.4), 10.002);
  EXPECT_EQ(s.step(10.003), 1u);
  EXPECT_EQ(s.counters().aligner.duplicates, 1u);
}

TEST(fusion_service, a_full_queue_drops_and_counts_rather_than_grows) {
  recorded out;
  auto c = two_aps();
  c.queue = 2;
  fusion_service s(c, {}, {}, out);
  for (std::uint32_t q = 0; q < 3; ++q) deliver(s, report("AP1", "dev", q, 1.0, 2.0), 10.0);
  EXPECT_EQ(s.counters().queue_full, 1u);
  s.finish(10.01);
  EXPECT_EQ(out.fixes.size(), 2u);
}

TEST(fusion_service, rejects_by_reason_and_fuses_only_its_partitions_devices) {
  recorded out;
  auto c = two_aps();
  c.part = partition_from_string("0/2");
  fusion_service s(c, {}, {}, out);
  std::string mine, theirs;
  for (int i = 0; mine.empty() || theirs.empty(); ++i) {
    const auto name = "dev" + std::to_string(i);
    (device_partition(name, 2) == 0 ? mine : theirs) = name;
  }
  deliver(s, report("AP1", theirs, 1, 1.0, 2.0), 10.0);
  auto other_site = report("AP1", mine, 1, 1.0, 2.0);
  other_site.site = "home";
  deliver(s, other_site, 10.0);
  const std::vector<std::uint8_t> junk{1, 2, 3};
  s.receive(report_topic("lab", "AP1", mine), junk, 10.0);
  deliver(s, report("AP1", mine, 1, 1.0, 2.0), 10.0);
  s.finish(10.1);
  const auto k = s.counters();
  EXPECT_EQ(k.other_partition, 1u);
  EXPECT_EQ(k.decoded, 1u);
  std::uint64_t rejected = 0;
  for (const auto& [why, n] : k.rejected) rejected += n;
  EXPECT_EQ(rejected, 2u);  // another site (its topic too), and three bytes that are no report
  // A site's area gives its dimensions: a 3-D report on a 2-D floor is no position there.
  auto on_floor = two_aps();
  on_floor.area_min_m = {0.0, 0.0};
  on_floor.area_max_m = {5.0, 5.0};
  fusion_service floor(on_floor, {}, {}, out);
  auto three_d = report("AP1", mine, 2, 1.0, 2.0);
  three_d.dims = 3;
  for (auto& t : three_d.tx) {
    t.mean = {1.0, 2.0, 1.0};
    t.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01};
  }
  deliver(floor, three_d, 10.0);
  EXPECT_EQ(floor.counters().rejected.at("dimensions other than the site's area"), 1u);
  ASSERT_EQ(out.fixes.size(), 1u);
  EXPECT_EQ(out.fixes[0].device, mine);
  EXPECT_THAT([] { partition_from_string("2/2"); }, testing::ThrowsMessage<error>(HasSubstr("must be K/N")));
  EXPECT_THAT([] { partition_from_string("1/x"); }, testing::ThrowsMessage<error>(HasSubstr("'1/x'")));
}

// While the broker is away, the reports queued at the agents cannot arrive: a packet must not
// give up on its APs meanwhile. The aligner's clock stands still until the connection is back.
TEST(fusion_service, an_outage_stops_the_aligners_clock) {
  recorded out;
  fusion_service s(two_aps(0.05), {}, {}, out);
  deliver(s, report("AP1", "dev", 5, 1.0, 2.0), 10.0);
  EXPECT_EQ(s.step(10.01), 0u);
  s.set_connected(false);
  EXPECT_EQ(s.step(10.5), 0u);   // 0.49 s of outage: not counted as waiting
  EXPECT_EQ(s.step(12.0), 0u);
  s.set_connected(true);
  EXPECT_EQ(s.step(12.02), 0u);  // 0.01 + 0.02 s waited in all: still within wait_s
  deliver(s, report("AP2", "dev", 5, 1.2, 2.4), 12.03);
  EXPECT_EQ(s.step(12.031), 1u);
  EXPECT_EQ(s.counters().aligner.complete_sets, 1u);
  EXPECT_EQ(*s.last_activity_s(), 12.03);
}

TEST(fusion_service, the_tracker_continues_a_device_and_passes_stale_fixes_through) {
  recorded out;
  auto c = two_aps();
  c.no_track = false;
  c.align.key = align_key::time;
  fusion_service s(c, {}, {}, out);
  for (int k = 0; k < 3; ++k) {
    const double t = 100.0 + 0.1 * k;
    deliver(s, report("AP1", "dev", static_cast<std::uint32_t>(k), 1.0 + 0.01 * k, 2.0, t), 10.0 + 0.1 * k);
    deliver(s, report("AP2", "dev", static_cast<std::uint32_t>(k), 1.0 + 0.01 * k, 2.0, t), 10.0 + 0.1 * k);
    s.step(10.0 + 0.1 * k + 0.001);
  }
  // A packet captured before the last one: passed through untracked, counted.
  deliver(s, report("AP1", "dev", 9, 1.0, 2.0, 100.05), 10.4);
  deliver(s, report("AP2", "dev", 9, 1.0, 2.0, 100.05), 10.4);
  s.step(10.401);
  ASSERT_EQ(out.fixes.size(), 4u);
  EXPECT_FALSE(out.fixes[0].tracked);  // a track starts
  EXPECT_TRUE(out.fixes[1].tracked);
  EXPECT_TRUE(out.fixes[2].tracked);
  EXPECT_FALSE(out.fixes[3].tracked);
  EXPECT_EQ(s.counters().out_of_order, 1u);
  EXPECT_NE(out.fixes[2].position, out.fixes[2].fused);  // the track smooths
}

TEST(fusion_service, finish_publishes_every_packet_still_waiting) {
  recorded out;
  fusion_service s(two_aps(10.0), {}, {}, out);
  deliver(s, report("AP1", "a", 1, 1.0, 2.0), 10.0);
  deliver(s, report("AP2", "b", 1, 1.0, 2.0), 10.0);
  EXPECT_EQ(s.step(10.1), 0u);
  deliver(s, report("AP1", "c", 1, 1.0, 2.0), 10.2);  // still queued at shutdown
  EXPECT_EQ(s.finish(10.3), 3u);
  EXPECT_EQ(s.counters().aligner.partial_sets, 3u);
}

TEST(fusion_service, a_packet_that_cannot_be_fused_is_counted_not_fatal) {
  recorded out;
  fusion_service s(two_aps(), {}, {}, out);
  auto three_d = report("AP2", "dev", 1, 1.0, 2.0);
  three_d.dims = 3;
  three_d.tx[0].mean = {1.0, 2.0, 0.5};
  three_d.tx[0].covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01};
  deliver(s, report("AP1", "dev", 1, 1.0, 2.0), 10.0);
  deliver(s, three_d, 10.0);
  EXPECT_EQ(s.step(10.01), 0u);
  const auto c = s.counters();
  ASSERT_EQ(c.not_fused.size(), 1u);
  EXPECT_THAT(c.not_fused.begin()->first, HasSubstr("reports 3-D"));
  EXPECT_THAT(summary(c), HasSubstr("2 reports decoded, 0 rejected; 1 packets (1 with every AP"));
}

// Where the rule fuses maps, only maps on the service's grid go in: another grid of the same cell
// count (another room, other --grid options) is refused, and so are maps whose grid is unknown (a
// version 1 agent). Fusing moments, the grid id is not looked at.
TEST(fusion_service, fuses_maps_only_of_its_own_grid) {
  const auto g = grid::make_regular_grid(std::vector<double>{0, 0}, std::vector<double>{3, 3}, std::vector<int>{2, 2});
  const auto other = grid::make_regular_grid(std::vector<double>{0, 0}, std::vector<double>{4, 3}, std::vector<int>{2, 2});
  const auto with_map = [&](const std::string& ap, std::uint64_t grid_id) {
    auto r = report(ap, "dev", 1, 1.5, 1.5);
    r.tx[0].map = {0.25f, 0.25f, 0.25f, 0.25f};
    r.grid_id = grid_id;
    return r;
  };
  recorded out;
  auto c = two_aps();
  c.method = fusion::method::probability_conflation;
  c.maps_grid_id = grid::grid_fingerprint(g);
  fusion::fuse_context context;
  context.grid = &g;
  fusion_service s(c, context, {}, out);
  deliver(s, with_map("AP1", grid::grid_fingerprint(g)), 10.0);
  deliver(s, with_map("AP2", grid::grid_fingerprint(other)), 10.0);
  deliver(s, with_map("AP2", 0), 10.0);
  s.step(10.01);
  const auto k = s.counters();
  EXPECT_EQ(k.decoded, 1u);
  EXPECT_EQ(k.rejected.at("maps on another grid than the service's"), 1u);
  EXPECT_EQ(k.rejected.at("maps without a grid id (an agent before report version 2)"), 1u);

  recorded moments_out;
  auto m = two_aps();
  m.maps_grid_id = grid::grid_fingerprint(g);  // set, but gauss reads no map
  fusion_service moments(m, {}, {}, moments_out);
  deliver(moments, with_map("AP1", grid::grid_fingerprint(other)), 10.0);
  deliver(moments, with_map("AP2", 0), 10.0);
  EXPECT_EQ(moments.step(10.01), 1u);
  EXPECT_TRUE(moments.counters().rejected.empty());

  // Averaging the means of two grids' networks is counted: they may be two rooms'.
  recorded averaged_out;
  auto a = two_aps();
  a.method = fusion::method::averaging;
  fusion_service averaging(a, {}, {}, averaged_out);
  deliver(averaging, with_map("AP1", grid::grid_fingerprint(g)), 10.0);
  deliver(averaging, with_map("AP2", grid::grid_fingerprint(other)), 10.0);
  EXPECT_EQ(averaging.step(10.01), 1u);
  EXPECT_EQ(averaging.counters().mixed_grids, 1u);
  EXPECT_EQ(moments.counters().mixed_grids, 0u);  // gauss with one id unknown: nothing to compare
}

// Shutdown flushes what waits; a report arriving after that has no packet to join: counted, so
// every decoded report is in a packet or a counter.
TEST(fusion_service, a_report_after_finish_is_counted_not_lost) {
  recorded out;
  fusion_service s(two_aps(), {}, {}, out);
  deliver(s, report("AP1", "dev", 7, 1.0, 2.0), 10.0);
  EXPECT_EQ(s.finish(10.001), 1u);  // AP2's report is still on its way: the packet goes without it
  EXPECT_THAT(out.fixes[0].missing_aps, ElementsAre("AP2"));
  deliver(s, report("AP2", "dev", 7, 1.2, 2.4), 10.002);
  const auto c = s.counters();
  EXPECT_EQ(c.decoded, 1u);
  EXPECT_EQ(c.after_finish, 1u);
  EXPECT_THAT(summary(c), HasSubstr("1 reports arrived after shutdown began (not fused)"));
}

TEST(fusion_service, its_config_is_checked) {
  recorded out;
  auto c = two_aps();
  c.site = "a/b";
  EXPECT_THAT([&] { fusion_service(c, {}, {}, out); }, testing::ThrowsMessage<error>(HasSubstr("site = 'a/b'")));
  c = two_aps();
  c.queue = 0;
  EXPECT_THAT([&] { fusion_service(c, {}, {}, out); }, testing::ThrowsMessage<error>(HasSubstr("queue = 0")));
}

}  // namespace
}  // namespace csipos::live
