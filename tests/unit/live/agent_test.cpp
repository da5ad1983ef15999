// SPDX-License-Identifier: MIT
// The AP agent as a class, fed Nexmon frames by the test and publishing to a fake: one report
// per packet with the networks' estimates (those of the deployed locator on the same rows, but
// for the chip's CSI quantisation), batches equal to packets one by one, the device filter, a
// packet missing a frame dropped at its age, the bound on reports awaiting the broker, and the
// checks on the networks it is given.
#include "csipos/capture/nexmon_encode.h"
#include "csipos/core/error.h"
#include "csipos/grid/grid_fingerprint.h"
#include "csipos/live/agent.h"
#include "csipos/model/checkpoint.h"
#include "csipos/pipeline/campaign.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

namespace csipos::live {
namespace {

using testing::HasSubstr;

struct recorded : report_publisher {
  std::vector<std::string> topics;
  std::vector<device_report> reports;
  std::size_t pending = 0;  // what in_flight() says
  void publish(const std::string& topic, std::span<const std::uint8_t> payload) override {
    topics.push_back(topic);
    reports.push_back(*decode_report_on_topic(topic, payload).report);
  }
  std::size_t in_flight() const override { return pending; }
};

class agent_test : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("csipos-agent-" + std::to_string(::getpid()));
    pipeline::campaign_request r;
    r.scenario = sim::preset("livingroom-multipoint");
    r.num_train = 200;
    r.num_test = 12;
    r.out_dir = dir_;
    pipeline::simulate_campaign(r);
    const io::dataset_reader train(dir_ / "train.h5");
    for (int tx = 0; tx < 2; ++tx) {
      model::model_spec s;
      s.input.ap = "AP2";
      s.input.tx = tx;
      s.network.hidden = {24, 20, 16, 12, 12};
      s.training.epochs = 1;
      s.training.batch_size = 32;
      s.grid.counts = {5, 5};
      nets_.push_back(model::to_inference(model::train_model(train, s)));
    }
  }
  static void TearDownTestSuite() {
    nets_.clear();
    std::filesystem::remove_all(dir_);
  }

  static agent_config config() {
    agent_config c;
    c.site = "lab";
    c.ap = "AP2";
    return c;
  }

  // Row i of the test set's AP 2 as the firmware sends it: one payload per (core, stream).
  static std::vector<std::vector<std::uint8_t>> frames_of(const io::dataset_chunk& rows, std::size_t i, std::uint16_t sequence,
                                                          std::uint8_t mac_last = 1) {
    const io::dataset_reader test(dir_ / "test.h5");
    const auto& h = test.header();
    const auto& ap = h.aps[1];
    const std::size_t row = static_cast<std::size_t>(h.numerology.num_subcarriers * ap.num_rx * ap.num_tx);
    capture::nexmon_header nh;
    nh.source_mac = {2, 0, 0, 0, 0, mac_last};
    nh.sequence = sequence;
    const double bw = h.numerology.num_subcarriers * 312.5e3;
    nh.chanspec = capture::nexmon_chanspec(bw > 60e6 ? 42 : bw > 30e6 ? 38 : 36, bw);
    return capture::encode_nexmon_row(std::span<const cf32>(rows.csi[1]).subspan(i * row, row), ap.num_rx, ap.num_tx, nh,
                                      capture::nexmon_options{.chip = capture::nexmon_chip::bcm4366c0});
  }

  static inline std::filesystem::path dir_;
  static inline std::vector<model::inference_model> nets_;
  const std::vector<std::string> files_{"tx0.ckpt", "tx1.ckpt"};
};

TEST_F(agent_test, one_report_per_packet_with_the_networks_estimates) {
  const io::dataset_reader test(dir_ / "test.h5");
  const auto rows = test.read(0, test.num_samples());
  recorded out;
  agent a(config(), nets_, files_, 77, out);
  const std::size_t n = rows.num_samples;
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& f : frames_of(rows, i, static_cast<std::uint16_t>(i))) a.take(f, 1000.0 + 0.01 * static_cast<double>(i), 5.0);
    a.report_ready([] { return 5.001; });
  }
  ASSERT_EQ(out.reports.size(), n);
  EXPECT_EQ(a.counters().published, n);
  EXPECT_EQ(a.counters().batches, n);
  // The latency ends when each report is handed over, after the networks: 1 ms here.
  ASSERT_EQ(a.counters().latency_s.size(), n);
  EXPECT_NEAR(a.counters().latency_s[0], 0.001, 1e-9);
  EXPECT_EQ(out.topics[0], "csipos/v1/lab/reports/AP2/020000000001");
  // The deployed locator on the dataset's own rows: the agent's differ only by the chip's
  // CSI format (a 12-bit mantissa), well under a millimetre here.
  model::locator reference(std::vector<model::inference_model>(nets_), test.header(), {.method = fusion::method::averaging,
                                                                                      .conflation = {},
                                                                                      .precision = nn::weight_precision::f32,
                                                                                      .threads = 1});
  model::locator::estimates e;
  reference.estimate(rows, e, false);
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& r = out.reports[i];
    EXPECT_EQ(r.sequence, i);
    EXPECT_EQ(r.model_id, 77u);
    EXPECT_EQ(r.grid_id, grid::grid_fingerprint(nets_[0].grid));  // both networks' one grid
    ASSERT_EQ(r.tx.size(), 2u);
    for (std::size_t b = 0; b < 2; ++b) {
      EXPECT_EQ(r.tx[b].tx, static_cast<int>(b));
      for (std::size_t j = 0; j < 2; ++j) worst = std::max(worst, std::abs(r.tx[b].mean[j] - e.means[(i * 2 + b) * 2 + j]));
    }
  }
  EXPECT_LT(worst, 1e-3) << "metres";
}

TEST_F(agent_test, a_batch_reports_what_the_packets_report_one_by_one) {
  const io::dataset_reader test(dir_ / "test.h5");
  const auto rows = test.read(0, 4);
  recorded one, many;
  agent a(config(), nets_, files_, 1, one), b(config(), nets_, files_, 1, many);
  for (std::size_t i = 0; i < 4; ++i) {
    for (const auto& f : frames_of(rows, i, static_cast<std::uint16_t>(i))) {
      a.take(f, 1000.0, 5.0);
      b.take(f, 1000.0, 5.0);
    }
    a.report_ready([] { return 5.0; });
  }
  EXPECT_EQ(b.num_ready(), 4u);
  b.report_ready([] { return 5.0; });
  EXPECT_EQ(b.counters().batches, 1u);
  ASSERT_EQ(many.reports.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t t = 0; t < 2; ++t) {
      for (std::size_t j = 0; j < 2; ++j) EXPECT_NEAR(many.reports[i].tx[t].mean[j], one.reports[i].tx[t].mean[j], 1e-5);
    }
  }
}

TEST_F(agent_test, filters_devices_drops_incomplete_packets_and_bounds_the_queue) {
  const io::dataset_reader test(dir_ / "test.h5");
  const auto rows = test.read(0, 3);
  recorded out;
  auto c = config();
  c.devices = {"02:00:00:00:00:01"};
  c.max_queued = 5;
  agent a(c, nets_, files_, 1, out);
  for (const auto& f : frames_of(rows, 0, 1, 9)) a.take(f, 1000.0, 5.0);  // another transmitter
  auto partial = frames_of(rows, 1, 2);
  partial.pop_back();  // one (core, stream) frame lost
  for (const auto& f : partial) a.take(f, 1000.0, 5.0);
  EXPECT_EQ(a.num_ready(), 0u);
  a.expire(1000.0 + 2 * c.max_frame_age_s);
  std::uint64_t dropped = 0;
  for (const auto& [why, n] : a.frames().dropped) dropped += n;
  EXPECT_EQ(dropped, 1u);
  EXPECT_EQ(a.counters().other_devices, 1u);
  out.pending = 5;  // the broker is away: five reports await it
  for (const auto& f : frames_of(rows, 2, 3)) a.take(f, 1001.0, 6.0);
  a.report_ready([] { return 6.0; });
  EXPECT_EQ(a.counters().queue_full, 1u);
  EXPECT_TRUE(out.reports.empty());
}

TEST_F(agent_test, refuses_networks_that_are_not_one_aps) {
  recorded out;
  auto stacked = nets_;
  stacked[1].spec.input.ap.reset();
  EXPECT_THAT([&] { agent(config(), stacked, files_, 1, out); }, testing::ThrowsMessage<error>(HasSubstr("stacks every AP")));
  auto other_ap = nets_;
  other_ap[1].spec.input.ap = "AP1";
  EXPECT_THAT([&] { agent(config(), other_ap, files_, 1, out); }, testing::ThrowsMessage<error>(HasSubstr("are not networks of one AP")));
  auto other_room = nets_;
  other_room[0].scenario = "livingroom-multipoint";
  other_room[1].scenario = "lab-los";
  EXPECT_THAT([&] { agent(config(), other_room, files_, 1, out); },
              testing::ThrowsMessage<error>(HasSubstr("'tx0.ckpt' (room 'livingroom-multipoint', area")));
  auto other_grid = nets_;
  other_grid[1].grid.points.resize(other_grid[1].grid.points.size() - 2);  // one point fewer
  EXPECT_THAT([&] { agent(config(), other_grid, files_, 1, out); },
              testing::ThrowsMessage<error>(HasSubstr("'tx0.ckpt' and 'tx1.ckpt' map onto different grids")));
  auto same_tx = nets_;
  same_tx[1].spec.input.tx = 0;
  EXPECT_THAT([&] { agent(config(), same_tx, files_, 1, out); },
              testing::ThrowsMessage<error>(HasSubstr("'tx0.ckpt' and 'tx1.ckpt' are both networks of TX 0")));
  const std::vector<std::string> twice{"tx0.ckpt", "tx0.ckpt"};
  EXPECT_THAT([&] { agent(config(), same_tx, twice, 1, out); }, testing::ThrowsMessage<error>(HasSubstr(": one --model given twice")));
  auto c = config();
  c.devices = {"not-a-mac"};
  EXPECT_THAT([&] { agent(c, nets_, files_, 1, out); }, testing::ThrowsMessage<error>(HasSubstr("'not-a-mac'")));
}

}  // namespace
}  // namespace csipos::live
