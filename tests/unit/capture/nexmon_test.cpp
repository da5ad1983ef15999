// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/capture/nexmon.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/pcap_reader.h"
#include "unit/io/golden_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>

namespace csipos::capture {
namespace testing_support = io::testing_support;
namespace {

using testing::HasSubstr;
using testing_support::fixtures_dir;

nexmon_import_options options_for(nexmon_chip chip, bool q_before_i = false) {
  nexmon_import_options o;
  o.decode.chip = chip;
  o.decode.q_before_i = q_before_i;
  return o;
}

struct raw_frames {
  std::vector<nexmon_frame> frames;
  std::vector<std::size_t> payload_bytes;
};

raw_frames decode_all(const std::string& file, nexmon_chip chip) {
  pcap_reader pcap(fixtures_dir / "nexmon" / file);
  raw_frames out;
  while (const auto p = pcap.next()) {
    const auto udp = udp_in_packet(pcap.link_type(), p->bytes);
    EXPECT_TRUE(udp.has_value());
    if (!udp) continue;
    EXPECT_EQ(udp->destination_port, 5500);
    auto r = decode_nexmon_payload(udp->payload, {.chip = chip});
    EXPECT_TRUE(r.frame.has_value()) << r.skip_reason;
    if (!r.frame) continue;
    out.frames.push_back(std::move(*r.frame));
    out.payload_bytes.push_back(p->bytes.size());
  }
  EXPECT_FALSE(pcap.truncated());
  return out;
}

TEST(nexmon_fixture, bcm4358_decodes_exactly) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto got = decode_all("example_4358.pcap", nexmon_chip::bcm4358);
  const auto golden = testing_support::read_golden_complex(fixtures_dir / "nexmon/example_4358.golden.h5", "/csi");
  ASSERT_EQ(got.frames.size(), golden.dims[0]);
  for (std::size_t f = 0; f < got.frames.size(); ++f) {
    const auto& h = got.frames[f].header;
    EXPECT_EQ(h.generation, 1);
    EXPECT_FALSE(h.rssi_dbm.has_value());
    EXPECT_EQ(h.chip_id, 0xdead);
    EXPECT_EQ(h.chanspec, 0xe29b);
    EXPECT_EQ(h.channel, 155);
    EXPECT_EQ(h.bandwidth_hz, 80e6);
    EXPECT_EQ(mac_to_string(h.source_mac), "00:12:34:56:78:9b");
    ASSERT_EQ(got.frames[f].csi.size(), 256u);
    // The reference (unpack_float without autoscale) works in fixed point at 2^9 and truncates
    // towards zero: golden = trunc(512 * exact) in each component.
    for (std::size_t k = 0; k < 256; ++k) {
      const auto exact = std::complex<double>(got.frames[f].csi[k]) * 512.0;
      const auto g = golden.values[f * 256 + k];
      EXPECT_EQ(g.real(), std::trunc(exact.real())) << f << " " << k;
      EXPECT_EQ(g.imag(), std::trunc(exact.imag())) << f << " " << k;
    }
  }
}

TEST(nexmon_fixture, bcm4366c0_decodes_up_to_the_references_per_packet_scale) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto got = decode_all("example_4366c0.pcap", nexmon_chip::bcm4366c0);
  const auto golden = testing_support::read_golden_complex(fixtures_dir / "nexmon/example_4366c0.golden.h5", "/csi");
  ASSERT_EQ(got.frames.size(), golden.dims[0]);
  ASSERT_EQ(got.frames.size(), 293u);
  for (std::size_t f = 0; f < got.frames.size(); ++f) {
    const auto& h = got.frames[f].header;
    EXPECT_EQ(h.generation, 1);
    EXPECT_EQ(h.chip_id, 0x006a);
    EXPECT_EQ(h.channel, 106);
    EXPECT_EQ(h.bandwidth_hz, 80e6);
    EXPECT_EQ(h.core, 0);
    EXPECT_EQ(h.stream, 0);
    // MATLAB's autoscale multiplies each packet by its own power of two and truncates; find it
    // from the strongest tone and check every tone against it.
    std::size_t top = 0;
    for (std::size_t k = 0; k < 256; ++k) {
      if (std::abs(golden.values[f * 256 + k]) > std::abs(golden.values[f * 256 + top])) top = k;
    }
    const double ratio = std::abs(golden.values[f * 256 + top]) / std::abs(std::complex<double>(got.frames[f].csi[top]));
    const double scale = std::exp2(std::round(std::log2(ratio)));
    EXPECT_NEAR(ratio / scale, 1.0, 0.01) << f;
    for (std::size_t k = 0; k < 256; ++k) {
      const auto exact = std::complex<double>(got.frames[f].csi[k]) * scale;
      const auto g = golden.values[f * 256 + k];
      EXPECT_EQ(g.real(), std::trunc(exact.real())) << f << " " << k;
      EXPECT_EQ(g.imag(), std::trunc(exact.imag())) << f << " " << k;
    }
  }
}

// The BCM4339 (Nexus 5) capture, 2850 frames of 80 MHz, against CSIKit's decoding: csipos groups
// each packet's 3 frames (spatial streams) into one row of 1 RX x 3 TX, CSIKit into 3 "antennas"
// of one frame, listed in buffer order (csipos: centred, an fftshift). On the 241 trained tones
// every value is equal; the guards and DC, which csipos leaves untrained, are 0.
TEST(nexmon_fixture, bcm4339_equals_the_reference_on_every_trained_tone) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto c = import_nexmon(fixtures_dir / "nexmon/example_4339.pcap", options_for(nexmon_chip::bcm4339));
  const auto ref = testing_support::read_golden_complex(fixtures_dir / "nexmon/example_4339.csikit.h5", "shape_0/csi");
  ASSERT_EQ(ref.dims, (std::vector<unsigned long long>{950, 256, 3, 1}));
  ASSERT_EQ(c.num_rows(), 950u);
  EXPECT_EQ(c.report.packets_read, 2850u);
  EXPECT_EQ(c.report.num_dropped(), 0u);
  ASSERT_EQ(c.num_rx, 1);
  ASSERT_EQ(c.num_tx, 3);
  ASSERT_EQ(c.numerology.used_subcarriers.size(), 241u);
  std::vector<bool> trained(256, false);
  for (const int i : c.numerology.used_subcarriers) trained[static_cast<std::size_t>(i)] = true;
  for (std::size_t row = 0; row < 950; ++row) {
    for (std::size_t i = 0; i < 256; ++i) {
      const std::size_t buffer = (i + 128) % 256;  // centred index i is CSIKit's entry (i + W/2) mod W
      for (std::size_t stream = 0; stream < 3; ++stream) {
        const auto got = c.csi[(i * 1 + 0) * 3 + stream + row * 256 * 3];
        if (!trained[i]) {
          ASSERT_EQ(got, cf32{}) << "row " << row << " index " << i;
          continue;
        }
        ASSERT_EQ(std::complex<double>(got.real(), got.imag()), ref.values[(row * 256 + buffer) * 3 + stream])
            << "row " << row << " index " << i << " stream " << stream;
      }
    }
  }
}

TEST(nexmon_fixture, bcm43455c0_int16_matches_and_padding_is_not_data) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto got = decode_all("example_43455c0.pcap", nexmon_chip::bcm43455c0);
  const auto golden = testing_support::read_golden_complex(fixtures_dir / "nexmon/example_43455c0.golden.h5", "/csi");
  ASSERT_EQ(got.frames.size(), 566u);
  // The reference skipped the 18 packets that carry 4 bytes of link-layer padding after the IP
  // datagram; its rows are the other 548 packets in order. csipos reads the padded ones too
  // (the IP length bounds the payload).
  std::size_t row = 0, padded = 0;
  for (std::size_t f = 0; f < got.frames.size(); ++f) {
    const auto& h = got.frames[f].header;
    EXPECT_EQ(h.generation, 2);
    ASSERT_TRUE(h.rssi_dbm.has_value());
    EXPECT_TRUE(*h.rssi_dbm < 0 && *h.rssi_dbm > -100) << *h.rssi_dbm;
    if (f == 0) {
      EXPECT_EQ(*h.rssi_dbm, -58);
    }
    EXPECT_EQ(h.chip_id, 0x0065);
    EXPECT_EQ(h.chanspec, 0xe02a);
    EXPECT_EQ(h.channel, 42);
    EXPECT_EQ(mac_to_string(h.source_mac), "98:de:d0:48:92:66");
    if (got.payload_bytes[f] != 1084) {
      ++padded;
      continue;
    }
    for (std::size_t k = 0; k < 256; ++k) {
      ASSERT_EQ(std::complex<double>(got.frames[f].csi[k]), golden.values[row * 256 + k]) << f << " " << k;
    }
    ++row;
  }
  EXPECT_EQ(padded, 18u);
  EXPECT_EQ(row, 548u);
}

TEST(nexmon_words, vector_decoding_equals_the_scalar_reference_bit_for_bit) {
  // decode_nexmon_words runs 8 words per AVX2 step where the CPU has it; every bit pattern
  // class (signs, exponents, magnitudes) must give exactly the scalar result, tails included.
  rng r(9);
  for (const std::size_t n : {1u, 7u, 8u, 9u, 256u, 259u}) {
    std::vector<std::uint8_t> bytes(4 * n);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(r() & 0xff);
    for (const auto chip : {nexmon_chip::bcm4358, nexmon_chip::bcm4366c0, nexmon_chip::bcm43455c0}) {
      std::vector<cf32> got(n);
      decode_nexmon_words(bytes, {.chip = chip}, got);
      for (std::size_t k = 0; k < n; ++k) {
        std::uint32_t w;
        std::memcpy(&w, bytes.data() + 4 * k, 4);
        const cf32 want = chip == nexmon_chip::bcm4358    ? decode_nexmon_float_4358(w)
                          : chip == nexmon_chip::bcm4366c0 ? decode_nexmon_float_4366c0(w)
                                                           : cf32(static_cast<float>(static_cast<std::int16_t>(w & 0xffff)),
                                                                  static_cast<float>(static_cast<std::int16_t>(w >> 16)));
        EXPECT_EQ(std::bit_cast<std::uint64_t>(got[k]), std::bit_cast<std::uint64_t>(want)) << to_string(chip) << " " << k;
      }
    }
  }
}

TEST(nexmon_import, fixture_becomes_centred_rows_on_the_chanspec_grid) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto c = import_nexmon(fixtures_dir / "nexmon/example_43455c0.pcap", options_for(nexmon_chip::bcm43455c0));
  EXPECT_EQ(c.num_rows(), 566u);
  EXPECT_EQ(c.num_rx, 1);
  EXPECT_EQ(c.num_tx, 1);
  EXPECT_EQ(c.numerology.num_subcarriers, 256);
  EXPECT_DOUBLE_EQ(c.numerology.carrier_hz, 5.21e9);  // channel 42
  // VHT80's 242 trained tones less subcarrier +2 (overwritten by PHY status).
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 241u);
  EXPECT_EQ(c.report.packets_read, 566u);
  EXPECT_EQ(c.report.rows_kept, 566u);
  // Centred order: subcarrier s sits at s + 128; raw word k = s for s >= 0, k = s + 256 below.
  const auto got = decode_all("example_43455c0.pcap", nexmon_chip::bcm43455c0);
  EXPECT_EQ(c.csi[static_cast<std::size_t>(128 + 10)], got.frames[0].csi[10]);
  EXPECT_EQ(c.csi[static_cast<std::size_t>(128 - 10)], got.frames[0].csi[256 - 10]);
  EXPECT_EQ(c.csi[128 + 2], cf32{});  // PHY status word, untrained
  EXPECT_EQ(c.csi[128], cf32{});      // DC
  for (std::size_t i = 1; i < c.num_rows(); ++i) EXPECT_LE(c.time_s[i - 1], c.time_s[i]);
}

// ---- constructed captures ---------------------------------------------------------------

void put16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xff));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  put16(b, static_cast<std::uint16_t>(v & 0xffff));
  put16(b, static_cast<std::uint16_t>(v >> 16));
}
void put16be(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v & 0xff));
}

// A new-firmware payload for chip 43455c0 at 20 MHz: CSI word k = (k + 100 core + 10 stream, -k).
std::vector<std::uint8_t> payload(int core, int stream, std::uint16_t seq, std::uint16_t chanspec = 0xd024,
                                  std::size_t words = 64, std::uint16_t chip_id = 0x0065) {
  std::vector<std::uint8_t> b;
  put16(b, 0x1111);
  b.push_back(0xd0);  // RSSI -48
  b.push_back(0x08);
  for (int i = 0; i < 6; ++i) b.push_back(static_cast<std::uint8_t>(0x10 + i));
  put16(b, static_cast<std::uint16_t>(seq << 4));
  put16(b, static_cast<std::uint16_t>(core | (stream << 3)));
  put16(b, chanspec);
  put16(b, chip_id);
  for (std::size_t k = 0; k < words; ++k) {
    put16(b, static_cast<std::uint16_t>(static_cast<std::int16_t>(k + 100 * core + 10 * stream)));
    put16(b, static_cast<std::uint16_t>(static_cast<std::int16_t>(-static_cast<int>(k))));
  }
  return b;
}

// Ethernet/IPv4/UDP around a payload, as a pcap record.
void record(std::vector<std::uint8_t>& pcap, const std::vector<std::uint8_t>& udp_payload, double t,
            std::uint16_t port = 5500) {
  std::vector<std::uint8_t> f(12, 0xff);
  put16be(f, 0x0800);
  const auto ip_len = static_cast<std::uint16_t>(20 + 8 + udp_payload.size());
  f.push_back(0x45), f.push_back(0);
  put16be(f, ip_len);
  put16be(f, 1), put16be(f, 0);
  f.push_back(64), f.push_back(17);
  put16be(f, 0);
  for (int i = 0; i < 8; ++i) f.push_back(10);
  put16be(f, 5500), put16be(f, port);
  put16be(f, static_cast<std::uint16_t>(8 + udp_payload.size())), put16be(f, 0);
  f.insert(f.end(), udp_payload.begin(), udp_payload.end());
  put32(pcap, static_cast<std::uint32_t>(t));
  put32(pcap, static_cast<std::uint32_t>((t - std::floor(t)) * 1e6));
  put32(pcap, static_cast<std::uint32_t>(f.size()));
  put32(pcap, static_cast<std::uint32_t>(f.size()));
  pcap.insert(pcap.end(), f.begin(), f.end());
}

std::vector<std::uint8_t> pcap_header() {
  std::vector<std::uint8_t> b;
  put32(b, 0xa1b2c3d4);
  put16(b, 2), put16(b, 4);
  put32(b, 0), put32(b, 0);
  put32(b, 65535), put32(b, 1);
  return b;
}

TEST(nexmon_import, groups_cores_and_streams_and_counts_what_it_drops) {
  auto cap = pcap_header();
  // Sequence 1: all 2 x 2 (core, stream); sequence 2: one missing; sequence 3: complete.
  for (int core = 0; core < 2; ++core)
    for (int stream = 0; stream < 2; ++stream) record(cap, payload(core, stream, 1), 100.0);
  record(cap, payload(0, 0, 2), 100.1);
  record(cap, payload(1, 0, 2), 100.1);
  record(cap, payload(0, 1, 2), 100.1);
  record(cap, payload(0, 0, 9), 100.15, 5600);               // another UDP port
  record(cap, payload(0, 0, 9, 0xd024, 20), 100.16);          // truncated CSI
  record(cap, payload(0, 0, 9, 0xf824), 100.17);              // bandwidth code 7
  for (int core = 0; core < 2; ++core)
    for (int stream = 0; stream < 2; ++stream) record(cap, payload(core, stream, 3), 100.2);
  const auto c = import_nexmon_bytes(cap, options_for(nexmon_chip::bcm43455c0));
  EXPECT_EQ(c.num_rx, 2);
  EXPECT_EQ(c.num_tx, 2);
  EXPECT_EQ(c.numerology.num_subcarriers, 64);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 55u);  // VHT20's 56 less subcarrier +28
  ASSERT_EQ(c.num_rows(), 2u);
  EXPECT_EQ(c.report.packets_read, 14u);
  EXPECT_EQ(c.report.dropped.at("incomplete (core, stream) group"), 1u);
  EXPECT_EQ(c.report.dropped.at("not UDP port 5500"), 1u);
  EXPECT_EQ(c.report.dropped.at("truncated CSI"), 1u);
  EXPECT_EQ(c.report.dropped.at("unknown bandwidth in chanspec"), 1u);
  EXPECT_NEAR(c.time_s[1] - c.time_s[0], 0.2, 1e-6);
  // Row 0, subcarrier +5 (centred index 37, raw word 5), RX core 1, stream 0: (5 + 100, -5).
  const std::size_t at = (37 * 2 + 1) * 2 + 0;
  EXPECT_EQ(c.csi[at], cf32(105.0f, -5.0f));
  EXPECT_EQ(c.csi[(37 * 2 + 0) * 2 + 1], cf32(15.0f, -5.0f));
  EXPECT_EQ(c.report.summary().find("read 14 packets, kept 2 rows; dropped: "), 0u);
}

TEST(nexmon_import, filters_and_q_before_i) {
  auto cap = pcap_header();
  record(cap, payload(0, 0, 1), 1.0);
  const auto other = mac_from_string("aa:bb:cc:dd:ee:ff");
  const auto none = import_nexmon_bytes(cap, [&] { auto o = options_for(nexmon_chip::bcm43455c0); o.source_mac = other; return o; }());
  EXPECT_EQ(none.num_rows(), 0u);
  EXPECT_EQ(none.report.dropped.at("other source MAC"), 1u);
  const auto swapped = import_nexmon_bytes(cap, options_for(nexmon_chip::bcm43455c0, true));
  ASSERT_EQ(swapped.num_rows(), 1u);
  EXPECT_EQ(swapped.csi[32 + 5], cf32(-5.0f, 5.0f));
  EXPECT_THROW(mac_from_string("aa:bb:cc"), error);
  for (const char* almost : {"02:00:00:00:00:0", "02:00:00:00:00:0x", " 2:00:00:00:00:00", "+2:00:00:00:00:00", "02-00-00-00-00-00",
                             "02:00:00:00:00:000"}) {
    EXPECT_THROW(mac_from_string(almost), error) << almost;
  }
  EXPECT_EQ(mac_from_string("0A:bB:00:ff:10:09"), (std::array<std::uint8_t, 6>{0x0a, 0xbb, 0x00, 0xff, 0x10, 0x09}));
  EXPECT_THROW(nexmon_chip_from_string("4360"), error);
}

TEST(nexmon_import, broken_captures_are_clear_errors_or_counted) {
  auto cap = pcap_header();
  for (int i = 0; i < 3; ++i) record(cap, payload(0, 0, static_cast<std::uint16_t>(i)), 1.0 + i);
  // Cut in the middle of the last record: two rows, the cut one counted.
  const std::vector<std::uint8_t> cut(cap.begin(), cap.end() - 100);
  const auto c = import_nexmon_bytes(cut, options_for(nexmon_chip::bcm43455c0));
  EXPECT_EQ(c.num_rows(), 2u);
  EXPECT_EQ(c.report.dropped.at("truncated record at the end of the capture"), 1u);
  // An absurd record length (4 GB) is a corrupt record, not an allocation.
  auto huge = cap;
  huge[24 + 8] = huge[24 + 9] = huge[24 + 10] = 0xff;
  huge[24 + 11] = 0xff;
  const auto h = import_nexmon_bytes(huge, options_for(nexmon_chip::bcm43455c0));
  EXPECT_EQ(h.num_rows(), 0u);
  EXPECT_EQ(h.report.dropped.at("truncated record at the end of the capture"), 1u);
  // The 4339 shares the 43455c0's layout (frames that name no chip: 0xdead, as old builds write).
  auto unnamed = pcap_header();
  for (int i = 0; i < 3; ++i) record(unnamed, payload(0, 0, static_cast<std::uint16_t>(i), 0xd024, 64, 0xdead), 1.0 + i);
  EXPECT_EQ(import_nexmon_bytes(unnamed, options_for(nexmon_chip::bcm4339)).csi,
            import_nexmon_bytes(unnamed, options_for(nexmon_chip::bcm43455c0)).csi);
  EXPECT_EQ(import_nexmon_bytes(unnamed, options_for(nexmon_chip::bcm4339)).num_rows(), 3u);
  // Frames that name the 43455c0 are not read as a 4339's.
  EXPECT_EQ(import_nexmon_bytes(cap, options_for(nexmon_chip::bcm4339)).report.dropped.at("of chip 43455c0 by its header, not --chip's"), 3u);
  // Wrong magic.
  auto bad = cap;
  bad[0] = 0;
  try {
    import_nexmon_bytes(bad, {});
    FAIL();
  } catch (const error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read 'capture in memory'"));
  }
  EXPECT_THROW(import_nexmon("/nonexistent.pcap", {}), error);
}

}  // namespace
}  // namespace csipos::capture
