// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/capture/esp32.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

namespace csipos::capture {
namespace {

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

}  // namespace
}  // namespace csipos::capture
