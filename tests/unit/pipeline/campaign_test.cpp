// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "csipos/pipeline/campaign.h"
#include "csipos/sim/campaign_paths.h"
#include "csipos/sim/channel_model.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <iterator>

namespace csipos::pipeline {

using namespace sim;
namespace {

class temp_dir {
 public:
  temp_dir() {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("csipos-sim-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
  }
  ~temp_dir() { std::filesystem::remove_all(path_); }
  std::filesystem::path operator/(const std::string& s) const { return path_ / s; }

 private:
  std::filesystem::path path_;
};

std::vector<char> bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

campaign_request small_request(const std::string& name, const std::filesystem::path& dir) {
  campaign_request r;
  r.scenario = preset(name);
  r.seed = 7;
  r.num_train = 150;
  r.num_test = 40;
  r.out_dir = dir;
  r.chunk_rows = 64;
  r.num_threads = 2;
  return r;
}

TEST(simulator, same_seed_gives_byte_identical_files_whatever_the_thread_count) {
  temp_dir a, b;
  auto ra = small_request("lab-los", a / "out");
  auto rb = small_request("lab-los", b / "out");
  rb.num_threads = 1;
  rb.chunk_rows = 50;
  simulate_campaign(ra);
  simulate_campaign(rb);
  // HDF5 chunking differs with nothing here: the writer's chunk height is its own default.
  EXPECT_EQ(bytes(a / "out/train.h5"), bytes(b / "out/train.h5"));
  EXPECT_EQ(bytes(a / "out/test.h5"), bytes(b / "out/test.h5"));
}

TEST(simulator, different_seeds_give_different_data) {
  temp_dir a, b;
  auto ra = small_request("lab-los", a / "out");
  auto rb = ra;
  rb.out_dir = b / "out";
  rb.seed = 8;
  simulate_campaign(ra);
  simulate_campaign(rb);
  EXPECT_NE(bytes(a / "out/train.h5"), bytes(b / "out/train.h5"));
}

TEST(simulator, files_follow_the_dataset_contract_for_every_preset) {
  for (const auto& name : preset_names()) {
    temp_dir dir;
    const auto summary = simulate_campaign(small_request(name, dir / "out"));
    const io::dataset_reader train(summary.train_path), test(summary.test_path);
    const auto s = preset(name);
    EXPECT_EQ(train.num_samples(), 150u) << name;
    EXPECT_EQ(test.num_samples(), 40u) << name;
    const auto& h = train.header();
    EXPECT_EQ(h.scenario, name);
    EXPECT_EQ(h.numerology.num_subcarriers, 256);
    EXPECT_EQ(h.numerology.used_subcarriers.size(), 242u);
    EXPECT_EQ(h.aps.size(), s.aps.size());
    EXPECT_EQ(h.aps[0].num_rx, 4);
    EXPECT_EQ(h.aps[0].num_tx, 2);
    EXPECT_TRUE(h.has_time);
    EXPECT_EQ(h.area_min_m[0], s.area.x_min);
    const auto rows = test.read(0, 40);
    for (std::size_t i = 0; i < 40; ++i) {
      EXPECT_GE(rows.positions[2 * i], s.area.x_min);
      EXPECT_LE(rows.positions[2 * i + 1], s.area.y_max);
    }
    // Trained tones carry power; the DC tone is zero.
    double power = 0.0;
    for (std::size_t k = 0; k < 256 * 8; ++k) power += std::norm(rows.csi[0][k]);
    EXPECT_GT(power, 0.0);
    EXPECT_EQ(rows.csi[0][128 * 8], cf32(0.0f));
  }
}

TEST(simulator, narrower_bandwidths_use_their_vht_numerology) {
  for (double bandwidth : {20e6, 40e6}) {
    temp_dir dir;
    auto r = small_request("kitchen-nlos", dir / "out");
    r.scenario.bandwidth_hz = bandwidth;
    r.scenario.ue.num_tx = 1;
    r.scenario.aps[0].num_rx = 1;
    const auto summary = simulate_campaign(r);
    const io::dataset_reader reader(summary.train_path);
    const auto& n = reader.header().numerology;
    EXPECT_EQ(n.num_subcarriers, bandwidth == 20e6 ? 64 : 128);
    EXPECT_EQ(n.used_subcarriers.size(), bandwidth == 20e6 ? 56u : 114u);
    EXPECT_EQ(reader.header().aps[0].num_rx, 1);
    const auto rows = reader.read(0, 1);
    EXPECT_GT(std::norm(rows.csi[0][n.used_subcarriers[0]]), 0.0f);
  }
}

TEST(simulator, holdout_split_keeps_train_and_test_rows_apart) {
  const auto s = preset("kitchen-nlos");
  const auto paths = plan_paths(s, 3, 800, 200);
  ASSERT_EQ(paths.train.size(), 800u);
  ASSERT_EQ(paths.test.size(), 200u);
  // Both come from one walk: the union of times is 0, dt, 2 dt, ... with no repeats.
  std::vector<double> times;
  for (const auto& p : paths.train) times.push_back(p.time_s);
  for (const auto& p : paths.test) times.push_back(p.time_s);
  std::sort(times.begin(), times.end());
  for (std::size_t i = 1; i < times.size(); ++i) {
    ASSERT_NEAR(times[i] - times[i - 1], 1.0 / s.train_trajectory.packet_rate_hz, 1e-9);
  }
}

TEST(simulator, impairments_change_the_csi_and_switching_them_off_gives_clean_csi) {
  scenario s = preset("lab-los");
  const pose p{2.5, 3.0, 0.4, 1.0};
  const channel_model impaired(s, 1, 0, 10.0);
  s.impairments = {.timing_offset = false, .sampling_rate_offset = false, .common_phase = false,
                   .agc = false, .noise = false, .rx_chain_phase = false};
  const channel_model clean(s, 1, 0, 10.0);
  std::vector<cf32> a(256 * 8), b(256 * 8), c(256 * 8);
  ray_set scratch;
  impaired.measured_csi(0, p, 5, a, scratch);
  clean.measured_csi(0, p, 5, b, scratch);
  clean.clean_csi(0, p, c, scratch);
  EXPECT_EQ(b, c);
  EXPECT_NE(a, c);
  // Two packets at the same pose differ only by their impairments.
  std::vector<cf32> a2(256 * 8);
  impaired.measured_csi(0, p, 6, a2, scratch);
  EXPECT_NE(a, a2);
}

TEST(simulator, bad_requests_are_refused_before_anything_is_written) {
  temp_dir dir;
  auto r = small_request("lab-los", dir / "out");
  r.num_test = 0;
  EXPECT_THROW(simulate_campaign(r), csipos::error);
  EXPECT_FALSE(std::filesystem::exists(dir / "out/train.h5"));
}

}  // namespace
}  // namespace csipos::pipeline
