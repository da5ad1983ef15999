// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/live/report_aligner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace csipos::live {
namespace {

using testing::ElementsAre;
using testing::HasSubstr;

device_report report(const std::string& ap, std::uint32_t sequence, double time_s, const std::string& device = "dev") {
  device_report r;
  r.site = "lab";
  r.ap = ap;
  r.device = device;
  r.sequence = sequence;
  r.time_s = time_s;
  tx_estimate t;
  t.mean = {1.0, 2.0};
  t.covariance = {0.01, 0.0, 0.0, 0.01};
  r.tx.push_back(t);
  return r;
}

std::vector<std::string> aps_of(const aligned_set& s) {
  std::vector<std::string> out;
  for (const auto& r : s.reports) out.push_back(r.ap);
  return out;
}

TEST(report_aligner, drops_and_counts_the_reports_of_aps_outside_its_list) {
  // An AP not in --aps would join the packets it reached first and be late for the others.
  report_aligner a({.aps = {"AP1"}});
  std::vector<aligned_set> out;
  a.add(report("AP2", 7, 100.0), 0.000, out);
  a.add(report("AP1", 7, 100.0), 0.001, out);
  a.add(report("AP2", 8, 100.1), 0.100, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_THAT(aps_of(out[0]), ElementsAre("AP1"));
  EXPECT_EQ(a.counters().other_aps, 2u);
  EXPECT_EQ(a.counters().late, 0u);
  EXPECT_THAT(a.expected_aps(0.2), ElementsAre("AP1"));
}

TEST(report_aligner, hands_on_a_packet_as_soon_as_every_ap_reported_in_any_order) {
  report_aligner a({.aps = {"AP1", "AP2", "AP3"}});
  std::vector<aligned_set> out;
  a.add(report("AP2", 7, 100.002), 0.000, out);
  a.add(report("AP3", 8, 100.010), 0.001, out);  // the next packet starts before this one is done
  a.add(report("AP1", 7, 100.001), 0.002, out);
  EXPECT_TRUE(out.empty());
  a.add(report("AP3", 7, 100.003), 0.003, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].sequence, 7u);
  EXPECT_EQ(out[0].time_s, 100.001);  // the earliest capture time
  EXPECT_THAT(aps_of(out[0]), ElementsAre("AP2", "AP1", "AP3"));
  EXPECT_TRUE(out[0].missing_aps.empty());
  EXPECT_EQ(a.counters().complete_sets, 1u);
}

TEST(report_aligner, a_packet_missing_an_ap_waits_then_goes_on_with_what_it_has_and_says_so) {
  report_aligner a({.aps = {"AP1", "AP2"}, .wait_s = 0.05});
  std::vector<aligned_set> out;
  a.add(report("AP1", 1, 5.0), 10.0, out);
  a.expire(10.049, out);
  EXPECT_TRUE(out.empty());
  a.expire(10.050, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_THAT(out[0].missing_aps, ElementsAre("AP2"));
  EXPECT_EQ(a.counters().partial_sets, 1u);
  // AP2's report arrives after the packet went on: late, dropped, counted.
  a.add(report("AP2", 1, 5.0), 10.06, out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(a.counters().late, 1u);
  EXPECT_EQ(a.counters().late_unexpected, 0u);  // the packet waited for AP2 and says it is missing
}

TEST(report_aligner, a_redelivered_report_is_counted_once) {
  report_aligner a({.aps = {"AP1", "AP2"}});
  std::vector<aligned_set> out;
  a.add(report("AP1", 3, 1.0), 0.0, out);
  a.add(report("AP1", 3, 1.0), 0.001, out);  // QoS 1 duplicate while the packet waits
  a.add(report("AP2", 3, 1.0), 0.002, out);
  a.add(report("AP2", 3, 1.0), 0.003, out);  // and one after it went on: a duplicate too, not late
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].reports.size(), 2u);
  EXPECT_EQ(a.counters().duplicates, 2u);
  EXPECT_EQ(a.counters().late, 0u);
}

// Sequence numbers are 12 bits: they wrap, and a device's counter comes back to old values. A
// straggler is late only within 10 wait_s of its packet; after that the number is a new packet.
TEST(report_aligner, a_sequence_number_is_a_new_packet_again_after_the_late_horizon) {
  report_aligner a({.aps = {"AP1", "AP2"}, .wait_s = 0.05});
  std::vector<aligned_set> out;
  for (const std::uint32_t seq : {4095u, 0u}) {
    a.add(report("AP1", seq, 0.0), 0.0, out);
    a.add(report("AP2", seq, 0.0), 0.001, out);
  }
  ASSERT_EQ(out.size(), 2u);
  a.add(report("AP1", 4095, 0.2), 0.2, out);  // 0.2 s after: AP1's report of the first packet again
  EXPECT_EQ(a.counters().duplicates, 1u);
  a.add(report("AP1", 4095, 0.6), 0.6, out);  // 0.6 s after (> 0.5 s): a new packet
  a.add(report("AP2", 4095, 0.6), 0.601, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[2].first_arrival_s, 0.6);
  EXPECT_EQ(a.counters().duplicates, 1u);
  EXPECT_EQ(a.counters().late, 0u);
}

TEST(report_aligner, learns_the_aps_and_stops_waiting_for_a_silent_one) {
  report_aligner a({.wait_s = 0.05, .ap_timeout_s = 1.0});
  std::vector<aligned_set> out;
  a.add(report("AP1", 1, 0.0), 0.0, out);  // only AP1 known yet: complete at once
  ASSERT_EQ(out.size(), 1u);
  a.add(report("AP2", 1, 0.0), 0.01, out);  // late for packet 1, but AP2 is now known
  EXPECT_EQ(a.counters().late, 1u);
  EXPECT_EQ(a.counters().late_unexpected, 1u);  // packet 1 did not wait for it: counted apart, said
  a.add(report("AP1", 2, 0.1), 0.1, out);
  EXPECT_EQ(out.size(), 1u);                // waits for AP2
  a.add(report("AP2", 2, 0.1), 0.11, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_THAT(a.expected_aps(0.5), ElementsAre("AP1", "AP2"));
  // AP2 goes silent: after ap_timeout_s AP1's packets go on alone, complete.
  a.add(report("AP1", 3, 2.0), 2.0, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(out[2].missing_aps.empty());
  EXPECT_THAT(a.expected_aps(2.0), ElementsAre("AP1"));
}

TEST(report_aligner, groups_by_capture_time_within_the_window) {
  report_aligner a({.key = align_key::time, .aps = {"AP1", "AP2"}, .time_window_s = 0.002});
  std::vector<aligned_set> out;
  a.add(report("AP1", 100, 50.0000), 0.0, out);
  a.add(report("AP2", 999, 50.0031), 0.0, out);  // another packet (3.1 ms later); sequences ignored
  a.add(report("AP2", 5, 50.0015), 0.0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].time_s, 50.0);
  EXPECT_EQ(out[0].reports.size(), 2u);
}

TEST(report_aligner, keeps_devices_apart_and_bounds_what_it_holds) {
  report_aligner a({.aps = {"AP1", "AP2"}, .max_open_sets = 2, .max_devices = 2});
  std::vector<aligned_set> out;
  a.add(report("AP1", 1, 0.0, "a"), 0.0, out);
  a.add(report("AP2", 1, 0.0, "b"), 0.0, out);  // same sequence, other device: not a's packet
  EXPECT_TRUE(out.empty());
  a.add(report("AP1", 1, 0.0, "c"), 0.0, out);  // a third device
  EXPECT_EQ(a.counters().dropped_devices, 1u);
  a.add(report("AP1", 2, 0.0, "a"), 0.0, out);
  a.add(report("AP1", 3, 0.0, "a"), 0.0, out);  // a's third open packet: its oldest goes on
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].device, "a");
  EXPECT_EQ(out[0].sequence, 1u);
  EXPECT_EQ(a.counters().evicted_sets, 1u);
  a.flush(0.0, out);
  EXPECT_EQ(out.size(), 4u);
}

TEST(report_aligner, forgets_silent_devices) {
  report_aligner a({.aps = {"AP1"}, .device_timeout_s = 10.0});
  std::vector<aligned_set> out;
  a.add(report("AP1", 1, 0.0, "a"), 0.0, out);
  a.expire(5.0, out);
  EXPECT_EQ(a.num_devices(), 1u);
  a.expire(10.5, out);
  EXPECT_EQ(a.num_devices(), 0u);
}

TEST(report_aligner, validates_its_config) {
  EXPECT_THAT([] { report_aligner({.wait_s = 0.0}); }, testing::ThrowsMessage<error>(HasSubstr("aligner_config::wait_s = 0")));
  EXPECT_THAT([] { report_aligner({.time_window_s = -1.0}); },
              testing::ThrowsMessage<error>(HasSubstr("aligner_config::time_window_s = -1")));
  EXPECT_THAT([] { report_aligner({.ap_timeout_s = 0.0}); }, testing::ThrowsMessage<error>(HasSubstr("aligner_config::ap_timeout_s = 0")));
  EXPECT_THAT([] { report_aligner({.max_open_sets = 0}); }, testing::ThrowsMessage<error>(HasSubstr("aligner_config::max_open_sets = 0")));
  EXPECT_THAT([] { report_aligner({.max_devices = 0}); }, testing::ThrowsMessage<error>(HasSubstr("aligner_config::max_devices = 0")));
  EXPECT_THAT([] { report_aligner({.device_timeout_s = 0.0}); },
              testing::ThrowsMessage<error>(HasSubstr("aligner_config::device_timeout_s = 0")));
  EXPECT_THAT([] { report_aligner({.aps = {"AP/1"}}); }, testing::ThrowsMessage<error>(HasSubstr("'AP/1'")));
  EXPECT_THAT([] { align_key_from_string("seq"); }, testing::ThrowsMessage<error>(HasSubstr("unknown alignment 'seq'")));
}

}  // namespace
}  // namespace csipos::live
