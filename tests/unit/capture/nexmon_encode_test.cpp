// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/capture/nexmon.h"
#include "csipos/capture/nexmon_encode.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/pcap_reader.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

namespace csipos::capture {
namespace {

using testing::HasSubstr;

bool same_bits(cf32 a, cf32 b) {
  return std::bit_cast<std::uint32_t>(a.real()) == std::bit_cast<std::uint32_t>(b.real()) &&
         std::bit_cast<std::uint32_t>(a.imag()) == std::bit_cast<std::uint32_t>(b.imag());
}

// Every value a chip can send comes back bit for bit (signed zeros included), whatever form of
// it the firmware chose (the format has several words per value: small mantissas, larger exponent).
TEST(nexmon_encode, every_decodable_value_round_trips_exactly) {
  rng r(7);
  for (int k = 0; k < 200000; ++k) {
    const auto w = static_cast<std::uint32_t>(r.uniform() * 4294967296.0);
    const cf32 v66 = decode_nexmon_float_4366c0(w), v58 = decode_nexmon_float_4358(w);
    ASSERT_TRUE(same_bits(decode_nexmon_float_4366c0(encode_nexmon_float_4366c0(v66)), v66)) << std::hex << w;
    ASSERT_TRUE(same_bits(decode_nexmon_float_4358(encode_nexmon_float_4358(v58)), v58)) << std::hex << w;
  }
}

// Any other value goes to the nearest point of the finest grid that holds its larger component:
// each component within half a step - at most 2^-11 (4366c0) / 2^-8 (4358) of the larger one,
// or half the smallest step, 2^(min_exp - 1), below the exponent's range.
TEST(nexmon_encode, other_values_go_to_the_nearest_representable_one) {
  rng r(8);
  for (int k = 0; k < 50000; ++k) {
    const double scale = std::ldexp(1.0, static_cast<int>(r.uniform() * 30.0) - 12);
    const cf32 v(static_cast<float>(scale * r.normal()), static_cast<float>(scale * r.normal()));
    const double m = std::max(std::abs(v.real()), std::abs(v.imag()));
    struct format {
      cf32 decoded;
      int bits, min_exp;
    };
    for (const auto& f : {format{decode_nexmon_float_4366c0(encode_nexmon_float_4366c0(v)), 11, -32},
                          format{decode_nexmon_float_4358(encode_nexmon_float_4358(v)), 8, -16}}) {
      // 1.001: when rounding carries the larger magnitude to 2^bits, the next exponent's step
      // is m / (2^bits - 1/2), a hair above m / 2^bits.
      const double half_step = std::max(1.001 * m * std::ldexp(1.0, -f.bits), std::ldexp(1.0, f.min_exp - 1));
      ASSERT_LE(std::abs(f.decoded.real() - v.real()), half_step) << v << " -> " << f.decoded;
      ASSERT_LE(std::abs(f.decoded.imag() - v.imag()), half_step) << v << " -> " << f.decoded;
    }
  }
}

TEST(nexmon_encode, saturates_beyond_the_range_and_flushes_below_it) {
  const cf32 big = decode_nexmon_float_4366c0(encode_nexmon_float_4366c0({1e30f, -1e30f}));
  EXPECT_EQ(big, cf32(2047.0f * std::ldexp(1.0f, 31), -2047.0f * std::ldexp(1.0f, 31)));
  const cf32 tiny = decode_nexmon_float_4366c0(encode_nexmon_float_4366c0({1e-20f, 0.0f}));
  EXPECT_EQ(tiny, cf32(0.0f, 0.0f));
  EXPECT_EQ(decode_nexmon_float_4358(encode_nexmon_float_4358({1e30f, 0.0f})).real(), 255.0f * std::ldexp(1.0f, 15));
}

std::vector<cf32> random_csi(std::size_t n, double scale, std::uint64_t seed) {
  rng r(seed);
  std::vector<cf32> v(n);
  for (auto& x : v) x = cf32(static_cast<float>(scale * r.normal()), static_cast<float>(scale * r.normal()));
  return v;
}

TEST(nexmon_decode, a_frame_that_names_another_chip_is_skipped_with_the_reason) {
  // The firmware's ids (0x0065 43455c0, 0x006a 4366c0) decide; 0xdead and others name no chip.
  for (const auto named : {nexmon_chip::bcm43455c0, nexmon_chip::bcm4366c0}) {
    EXPECT_EQ(chip_named_by(chip_id_of(named)), named);
    nexmon_header h;
    h.chanspec = nexmon_chanspec(36, 20e6);
    h.chip_id = chip_id_of(named);
    const auto payload = encode_nexmon_payload(h, random_csi(64, 100.0, 5), {.chip = named});
    for (const auto chip : {nexmon_chip::bcm4339, nexmon_chip::bcm43455c0, nexmon_chip::bcm4358, nexmon_chip::bcm4366c0}) {
      const auto got = decode_nexmon_payload(payload, {.chip = chip});
      EXPECT_EQ(got.frame.has_value(), chip == named) << to_string(chip);
      if (chip != named) {
        EXPECT_EQ(got.skip_reason, fmt::format("of chip {} by its header, not --chip's", to_string(named)));
      }
    }
  }
  EXPECT_FALSE(chip_named_by(0xdead));
  EXPECT_FALSE(chip_named_by(0));
  EXPECT_EQ(chip_id_of(nexmon_chip::bcm4358), 0xdead);
}

TEST(nexmon_encode, payloads_decode_to_their_header_and_csi_for_every_chip) {
  for (const auto chip : {nexmon_chip::bcm4339, nexmon_chip::bcm43455c0, nexmon_chip::bcm4358, nexmon_chip::bcm4366c0}) {
    for (const bool q_first : {false, true}) {
      const nexmon_options o{.chip = chip, .q_before_i = q_first};
      nexmon_header h;
      h.rssi_dbm = -57;
      h.frame_control = 0x88;
      h.source_mac = {0x02, 0x11, 0x22, 0x33, 0x44, 0x55};
      h.sequence = 4000, h.fragment = 3;
      h.core = 3, h.stream = 2;
      h.chanspec = nexmon_chanspec(42, 80e6);
      h.chip_id = 0x4366;
      // Integer-valued CSI for the int16 chips (exact there), any values for the float chips.
      auto csi = random_csi(256, 900.0, 3);
      if (chip == nexmon_chip::bcm4339 || chip == nexmon_chip::bcm43455c0)
        for (auto& x : csi) x = cf32(std::nearbyint(x.real()), std::nearbyint(x.imag()));
      const auto payload = encode_nexmon_payload(h, csi, o);
      const auto got = decode_nexmon_payload(payload, o);
      ASSERT_TRUE(got.frame) << got.skip_reason;
      const auto& g = got.frame->header;
      EXPECT_EQ(g.generation, 2);
      EXPECT_EQ(g.rssi_dbm, -57);
      EXPECT_EQ(g.frame_control, 0x88);
      EXPECT_EQ(g.source_mac, h.source_mac);
      EXPECT_EQ(g.sequence, 4000);
      EXPECT_EQ(g.fragment, 3);
      EXPECT_EQ(g.core, 3);
      EXPECT_EQ(g.stream, 2);
      EXPECT_EQ(g.channel, 42);
      EXPECT_EQ(g.bandwidth_hz, 80e6);
      EXPECT_EQ(g.chip_id, 0x4366);
      const bool int16 = chip == nexmon_chip::bcm4339 || chip == nexmon_chip::bcm43455c0;
      const double tol = chip == nexmon_chip::bcm4358 ? std::ldexp(1.0, -7) : std::ldexp(1.0, -10);
      for (std::size_t i = 0; i < csi.size(); ++i) {
        const double m = std::max(std::abs(csi[i].real()), std::abs(csi[i].imag()));
        if (int16) {
          ASSERT_EQ(got.frame->csi[i], csi[i]) << i;  // integers: exact
        } else {
          ASSERT_LE(std::abs(got.frame->csi[i] - csi[i]), 1.5 * tol * m) << i;
        }
      }
    }
  }
}

TEST(nexmon_encode, refuses_a_payload_it_could_not_read_back) {
  nexmon_header h;
  h.chanspec = nexmon_chanspec(36, 80e6);
  const std::vector<cf32> short_csi(64);
  EXPECT_THAT([&] { encode_nexmon_payload(h, short_csi, {}); },
              testing::ThrowsMessage<error>(HasSubstr("64 CSI values for a 256-point FFT")));
  h.core = 8;
  const std::vector<cf32> csi(256);
  EXPECT_THAT([&] { encode_nexmon_payload(h, csi, {}); }, testing::ThrowsMessage<error>(HasSubstr("core 8")));
  EXPECT_THAT([] { nexmon_chanspec(36, 30e6); }, testing::ThrowsMessage<error>(HasSubstr("30 MHz")));
  h.core = 0;
  h.sequence = 4096;
  EXPECT_THAT([&] { encode_nexmon_payload(h, csi, {}); }, testing::ThrowsMessage<error>(HasSubstr("sequence 4096")));
  h.sequence = 1;
  h.generation = 1;
  EXPECT_THAT([&] { encode_nexmon_payload(h, csi, {}); }, testing::ThrowsMessage<error>(HasSubstr("generation 1")));
}

// The int16 chips round to the nearest integer and saturate.
TEST(nexmon_encode, int16_chips_round_and_saturate) {
  nexmon_header h;
  h.chanspec = nexmon_chanspec(6, 20e6);
  std::vector<cf32> csi(64, cf32(2.5f, -2.5f));
  csi[1] = cf32(1e6f, -1e6f);
  csi[2] = cf32(0.49f, -0.51f);
  const nexmon_options o{.chip = nexmon_chip::bcm43455c0};
  const auto got = decode_nexmon_payload(encode_nexmon_payload(h, csi, o), o);
  ASSERT_TRUE(got.frame);
  EXPECT_EQ(got.frame->csi[0], cf32(2.0f, -2.0f));  // ties to even
  EXPECT_EQ(got.frame->csi[1], cf32(32767.0f, -32768.0f));
  EXPECT_EQ(got.frame->csi[2], cf32(0.0f, -1.0f));
}

TEST(nexmon_encode, udp_frames_carry_a_valid_ipv4_header) {
  const std::vector<std::uint8_t> payload(1042, 0xab);
  const auto f = nexmon_udp_frame(payload);
  ASSERT_EQ(f.size(), 42 + payload.size());
  std::uint32_t sum = 0;  // the one's-complement sum over a valid header is 0xffff
  for (std::size_t k = 14; k < 34; k += 2) sum += static_cast<std::uint32_t>(f[k] << 8 | f[k + 1]);
  while (sum >> 16) sum = (sum & 0xffff) + (sum >> 16);
  EXPECT_EQ(sum, 0xffffu);
  const auto udp = udp_in_packet(1, f);
  ASSERT_TRUE(udp);
  EXPECT_EQ(udp->destination_port, 5500);
  EXPECT_TRUE(std::equal(udp->payload.begin(), udp->payload.end(), payload.begin(), payload.end()));
}

// A 2 x 2 campaign written as the firmware would send it and imported back: the rows, their
// order and their times survive; the CSI to the format's precision (fftshift undone and redone).
TEST(nexmon_encode, a_written_capture_imports_back_to_its_rows) {
  const std::size_t w = 256, rows = 5;
  const nexmon_options o{.chip = nexmon_chip::bcm4366c0};
  std::vector<std::vector<cf32>> sent;  // [row * 4 + slot] in raw FFT order
  pcap_writer pcap;
  for (std::size_t row = 0; row < rows; ++row) {
    for (int core = 0; core < 2; ++core) {
      for (int stream = 0; stream < 2; ++stream) {
        nexmon_header h;
        h.source_mac = {2, 0, 0, 0, 0, 1};
        h.sequence = static_cast<std::uint16_t>(100 + row);
        h.core = core, h.stream = stream;
        h.chanspec = nexmon_chanspec(155, 80e6);
        auto csi = random_csi(w, 300.0, 10 * row + static_cast<std::uint64_t>(2 * core + stream));
        pcap.add(1700000000.0 + 0.01 * static_cast<double>(row), nexmon_udp_frame(encode_nexmon_payload(h, csi, o)));
        sent.push_back(std::move(csi));
      }
    }
  }
  nexmon_import_options io;
  io.decode = o;
  io.phy_status_words = false;
  const auto c = import_nexmon_bytes(pcap.bytes(), io);
  ASSERT_EQ(c.report.rows_kept, rows);
  ASSERT_EQ(c.num_rx, 2);
  ASSERT_EQ(c.num_tx, 2);
  std::vector<std::uint8_t> trained(w, 0);
  for (const int i : c.numerology.used_subcarriers) trained[static_cast<std::size_t>(i)] = 1;
  for (std::size_t row = 0; row < rows; ++row) {
    EXPECT_NEAR(c.time_s[row], 1700000000.0 + 0.01 * static_cast<double>(row), 1e-6);
    for (std::size_t i = 0; i < w; ++i) {
      const std::size_t raw = (i + w / 2) % w;  // centred index i holds raw FFT word i - W/2 mod W
      for (std::size_t slot = 0; slot < 4; ++slot) {
        const cf32 got = c.csi[(row * w + i) * 4 + slot];
        const cf32 want = trained[i] ? sent[row * 4 + slot][raw] : cf32{};
        ASSERT_LE(std::abs(got - want), 2e-3 * (std::abs(want) + 1.0)) << row << " " << i << " " << slot;
      }
    }
  }
}

}  // namespace
}  // namespace csipos::capture
