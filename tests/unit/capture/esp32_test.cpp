// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/capture/esp32.h"
#include "csipos/capture/intel5300.h"
#include "unit/io/golden_support.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

namespace csipos::capture {
namespace {

using io::testing_support::fixtures_dir;

// A CSI_DATA line whose buffer entry k (subcarrier k or k - 64) of the L-LTF holds
// (imag, real) = (k % 7 - 3, k % 11 - 5) and of the HT-LTF (-(k % 5), k % 3 + 1).
std::string line(const std::string& mac, int sig_mode, int secondary, std::uint32_t ts, bool with_ht = true) {
  std::string data;
  for (int k = 0; k < 64; ++k) data += fmt::format("{} {} ", k % 7 - 3, k % 11 - 5);
  if (with_ht) {
    for (int k = 0; k < 64; ++k) data += fmt::format("{} {} ", -(k % 5), k % 3 + 1);
  }
  data.pop_back();
  const int len = with_ht ? 256 : 128;
  return fmt::format("CSI_DATA,STA,{},-43,11,{},0,0,1,0,0,0,0,0,-93,0,6,{},{},0,100,0,0,0,{},[{}]\n", mac, sig_mode,
                     secondary, ts, len, data);
}

TEST(esp32_import, lltf_uses_the_documented_imag_real_order_and_subcarrier_order) {
  const std::string csv = "type,role,mac,rssi,rate,sig_mode,mcs,bandwidth,smoothing,not_sounding,aggregation,stbc,"
                          "fec_coding,sgi,noise_floor,ampdu_cnt,channel,secondary_channel,local_timestamp,ant,sig_len,"
                          "rx_state,real_time_set,real_timestamp,len,CSI_DATA\n" +
                          line("AA:BB:CC:00:11:22", 1, 0, 1000) + line("AA:BB:CC:00:11:22", 0, 0, 2000, false);
  const auto c = import_esp32_text(csv, {});
  ASSERT_EQ(c.num_rows(), 2u);
  EXPECT_EQ(c.numerology.num_subcarriers, 64);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 52u);
  EXPECT_DOUBLE_EQ(c.numerology.carrier_hz, 2.437e9);  // channel 6
  // Subcarrier +5: buffer entry 5 -> (imag 2, real 0); subcarrier -5: entry 59 -> (imag 0, real -1).
  EXPECT_EQ(c.csi[32 + 5], cf32(0.0f, 2.0f));
  EXPECT_EQ(c.csi[32 - 5], cf32(59 % 11 - 5, 59 % 7 - 3));
  EXPECT_EQ(c.csi[32], cf32{});       // DC untrained
  EXPECT_EQ(c.csi[32 + 27], cf32{});  // beyond the L-LTF
  EXPECT_NEAR(c.time_s[1] - c.time_s[0], 1e-3, 1e-12);
}

TEST(esp32_import, htltf_skips_non_ht_frames) {
  const std::string csv = line("aa:bb:cc:00:11:22", 1, 0, 10) + line("aa:bb:cc:00:11:22", 0, 0, 20, false);
  esp32_import_options o;
  o.ltf = esp32_ltf::htltf;
  const auto c = import_esp32_text(csv, o);
  ASSERT_EQ(c.num_rows(), 1u);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 56u);
  EXPECT_EQ(c.csi[32 + 28], cf32(28 % 3 + 1, -(28 % 5)));
  EXPECT_EQ(c.report.dropped.at("no HT-LTF (non-HT frame)"), 1u);
}

TEST(esp32_import, bad_lines_are_counted_and_the_clock_unwraps) {
  const std::string csv = line("aa:bb:cc:00:11:22", 1, 0, 4294967000u) + "garbage line\n" +
                          line("aa:bb:cc:00:11:22", 1, 1, 5) + "CSI_DATA,STA,aa,1,2\n" + line("11:11:11:11:11:11", 1, 0, 6) +
                          line("aa:bb:cc:00:11:22", 1, 0, 704) + "CSI_DATA" + line("x", 1, 0, 1).substr(8, 60) + ",[1 2 x]\n";
  esp32_import_options o;
  o.source_mac = "AA:BB:CC:00:11:22";
  const auto c = import_esp32_text(csv, o);
  ASSERT_EQ(c.num_rows(), 2u);
  EXPECT_NEAR(c.time_s[1] - c.time_s[0], 1e-6 * 1000, 1e-9);  // 2^32 wrap
  EXPECT_EQ(c.report.dropped.at("not a CSI_DATA line"), 1u);
  EXPECT_EQ(c.report.dropped.at("HT40 layout (secondary channel) not supported"), 1u);
  EXPECT_EQ(c.report.dropped.at("wrong number of fields"), 2u);
  EXPECT_EQ(c.report.dropped.at("other source MAC"), 1u);
  EXPECT_THROW(esp32_ltf_from_string("stbc"), error);
}

// `len` is the firmware's buffer, which the tool may print only in part; more values than it,
// or an odd count (a line cut mid-pair), is a damaged line.
TEST(esp32_import, fewer_values_than_len_are_read_more_or_an_odd_count_dropped) {
  auto short_line = line("aa:bb:cc:00:11:22", 1, 0, 10, false);  // 128 values
  const auto at = short_line.find(",128,[");
  const auto with_len = [&](int len) { return short_line.substr(0, at) + fmt::format(",{},[", len) + short_line.substr(at + 6); };
  auto odd = with_len(128);
  odd.replace(odd.rfind(' '), odd.size() - odd.rfind(' '), "]\n");  // the last value cut off: 127
  const auto c = import_esp32_text(with_len(384) + with_len(64) + odd, {});
  EXPECT_EQ(c.num_rows(), 1u);
  EXPECT_EQ(c.report.dropped.at("more CSI values than len"), 1u);
  EXPECT_EQ(c.report.dropped.at("odd number of CSI values"), 1u);
}

// The real ESP32-CSI-Tool log, against CSIKit's decoding: CSIKit reads each pair real first and
// lists the buffer's 64 entries as they come (subcarriers 0..31, -32..-1); Espressif documents
// the imaginary part first, so csipos's value is j conj(CSIKit's) - the documented permutation.
TEST(esp32_fixture, real_log_matches_the_reference_decoding_up_to_the_documented_pair_order) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto c = import_esp32(fixtures_dir / "esp32/example_data.csv", {});
  const auto ref = io::testing_support::read_golden_complex(fixtures_dir / "esp32/example_data.csikit.h5", "shape_0/csi");
  ASSERT_EQ(ref.dims, (std::vector<unsigned long long>{60, 64, 1}));
  ASSERT_EQ(c.num_rows(), 60u);  // every line: len 384, 128 values printed
  EXPECT_EQ(c.report.packets_read, 60u);
  std::size_t compared = 0;
  for (std::size_t i = 0; i < 60; ++i) {
    for (const int index : c.numerology.used_subcarriers) {
      const int s = subcarrier_number(index, 64);
      const auto k = static_cast<std::size_t>(s >= 0 ? s : s + 64);
      const auto want = std::complex<double>(0, 1) * std::conj(ref.values[i * 64 + k]);
      const auto got = c.csi[i * 64 + static_cast<std::size_t>(index)];
      ASSERT_EQ(std::complex<double>(got.real(), got.imag()), want) << "frame " << i << ", subcarrier " << s;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 60u * 52u);
}

// The 100 Hz log has one line of 127 values, on which CSIKit itself fails: dropped and counted,
// every other line imported.
TEST(esp32_fixture, a_real_log_with_a_cut_line_keeps_the_others) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto c = import_esp32(fixtures_dir / "esp32/example_100hz_pitraffic.csv", {});
  EXPECT_EQ(c.report.packets_read, 834u);
  EXPECT_EQ(c.num_rows(), 833u);
  ASSERT_EQ(c.report.dropped.size(), 1u);
  EXPECT_EQ(c.report.dropped.at("odd number of CSI values"), 1u);
}

}  // namespace
}  // namespace csipos::capture
