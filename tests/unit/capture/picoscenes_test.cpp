// SPDX-License-Identifier: MIT
// PicoScenes files: frames built by a small writer (the modular layout of picoscenes.h) so
// parsing is tested on a bare clone, and the real AX200 and Intel 5300 captures of the fixtures
// against CSIKit's decoding.
#include "csipos/capture/picoscenes.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/record_stream.h"
#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "unit/capture/intel5300_writer.h"
#include "unit/io/golden_support.h"

#include <gtest/gtest.h>

#include <cstring>

namespace csipos::capture {
namespace {

using io::testing_support::fixtures_dir;

struct bytes {
  std::vector<std::uint8_t> v;
  template <typename T>
  bytes& put(T x) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&x);
    v.insert(v.end(), p, p + sizeof x);
    return *this;
  }
  bytes& put(const std::vector<std::uint8_t>& x) {
    v.insert(v.end(), x.begin(), x.end());
    return *this;
  }
};

std::vector<std::uint8_t> segment(const std::string& name, std::uint16_t version, const std::vector<std::uint8_t>& payload) {
  bytes s;
  s.put(static_cast<std::uint32_t>(1 + name.size() + 1 + 2 + payload.size()));
  s.put(static_cast<std::uint8_t>(name.size() + 1));
  s.v.insert(s.v.end(), name.begin(), name.end());
  s.v.push_back(0);
  s.put(version).put(payload);
  return s.v;
}

struct constructed_frame {
  std::uint16_t device = 0x2100;  // AX210
  std::uint64_t timestamp = 0;
  std::optional<std::uint32_t> mvm_clock_us = 5000;
  std::int8_t format = 1;  // HT
  std::uint16_t cbw = 20;
  std::uint64_t carrier_hz = 5180000000;
  std::uint16_t tones = 56;
  std::uint8_t num_tx = 1, num_rx = 2, antenna_sel = 0;
  std::int16_t offset = 0;
  std::uint16_t csi_version = 4;
  std::array<std::uint8_t, 6> transmitter{0x00, 0x16, 0xea, 0x12, 0x34, 0x56};
  std::uint8_t frame_control = 0x88;  // QoS data
  std::vector<std::uint8_t> iwl5300_csi;  // for device 0x5300
};

// One frame as PicoScenes writes it; MVM value (rx, tx, k) = (1000 rx + 100 tx + k, -k).
void append(std::vector<std::uint8_t>& out, const constructed_frame& f) {
  bytes basic;  // RxSBasic v3
  basic.put(f.device).put(f.timestamp).put(std::uint16_t{5180}).put(std::uint16_t{5180}).put(f.cbw).put(std::uint8_t{1});
  basic.put(f.cbw).put(std::uint16_t{800}).put(std::uint8_t{4}).put(f.num_tx).put(std::uint8_t{0}).put(f.num_rx);
  basic.put(std::uint8_t{1}).put(std::uint8_t{0}).put(std::int8_t{-90}).put(std::int8_t{-40}).put(std::int8_t{-41}).put(std::int8_t{-42}).put(std::int8_t{-128});
  std::vector<std::uint8_t> data;
  if (f.device == 0x5300) {
    data = f.iwl5300_csi;
  } else {
    bytes d;
    for (int rx = 0; rx < f.num_rx; ++rx) {
      for (int tx = 0; tx < f.num_tx; ++tx) {
        for (int k = 0; k < f.tones; ++k) d.put(static_cast<std::int16_t>(1000 * rx + 100 * tx + k)).put(static_cast<std::int16_t>(-k));
      }
    }
    data = d.v;
  }
  bytes csi;
  csi.put(f.device);
  if (f.csi_version >= 4) csi.put(std::uint8_t{67});
  csi.put(f.format).put(f.cbw).put(f.carrier_hz).put(std::uint64_t{20000000}).put(std::uint32_t{312500}).put(f.tones);
  csi.put(f.num_tx).put(f.num_rx).put(std::uint8_t{0});
  if (f.csi_version >= 3) csi.put(std::uint16_t{1});
  csi.put(f.antenna_sel);
  if (f.csi_version >= 2) csi.put(f.offset);
  csi.put(static_cast<std::uint32_t>(data.size())).put(data);
  std::vector<std::vector<std::uint8_t>> segments{segment("RxSBasic", 3, basic.v), segment("ExtraInfo", 1, std::vector<std::uint8_t>(28, 0x5a))};
  if (f.mvm_clock_us) {
    bytes mvm;
    mvm.put(std::uint16_t{272});
    std::vector<std::uint8_t> header(272, 0);
    std::memcpy(header.data() + 88, &*f.mvm_clock_us, 4);
    mvm.put(header);
    segments.push_back(segment("MVMExtra", 1, mvm.v));
  }
  segments.push_back(segment("CSI", f.csi_version, csi.v));
  bytes body;
  body.put(std::uint32_t{0x20150315}).put(std::uint16_t{1}).put(static_cast<std::uint8_t>(segments.size()));
  for (const auto& s : segments) body.put(s);
  std::vector<std::uint8_t> mpdu(28, 0);  // frame control, duration, three addresses, sequence
  mpdu[0] = f.frame_control;
  mpdu[22] = 0x30, mpdu[23] = 0x12;  // sequence control: fragment 0, sequence 0x123
  std::memcpy(mpdu.data() + 4, "\xff\xff\xff\xff\xff\xff", 6);
  std::memcpy(mpdu.data() + 10, f.transmitter.data(), 6);
  body.put(mpdu);
  bytes frame;
  frame.put(static_cast<std::uint32_t>(body.v.size())).put(body.v);
  out.insert(out.end(), frame.v.begin(), frame.v.end());
}

TEST(picoscenes_parse, constructed_frames_come_back_field_by_field) {
  std::vector<std::uint8_t> file;
  constructed_frame f;
  append(file, f);
  for (const std::uint16_t version : {std::uint16_t{1}, std::uint16_t{2}, std::uint16_t{3}}) {  // every CSI segment layout
    constructed_frame g = f;
    g.csi_version = version;
    g.mvm_clock_us = 6000u + version;
    append(file, g);
  }
  const auto p = parse_picoscenes(file);
  ASSERT_EQ(p.frames.size(), 4u) << p.report.summary();
  EXPECT_EQ(p.report.num_dropped(), 0u);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& r = p.frames[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(r.device, picoscenes_device::ax210);
    EXPECT_EQ(r.csi_version, i == 0 ? 4 : static_cast<int>(i));
    EXPECT_EQ(r.firmware_version, i == 0 ? 67 : 0);
    EXPECT_EQ(r.packet_format, 1);
    EXPECT_EQ(r.bandwidth_mhz, 20);
    EXPECT_EQ(r.carrier_hz, 5180000000u);
    EXPECT_EQ(r.num_tones, 56);
    EXPECT_EQ(r.num_rx, 2);
    EXPECT_EQ(r.num_tx, 1);
    EXPECT_EQ(r.mvm_clock_us, i == 0 ? 5000u : 6000u + i);
    EXPECT_EQ(r.transmitter, f.transmitter);
    EXPECT_EQ(r.sequence, 0x0123);
    ASSERT_EQ(r.csi.size(), 112u);
    EXPECT_EQ(r.csi[56 + 3], cf32(1003, -3));  // rx 1, tone 3
  }
  // A frame without a transmitter address (ACK) and a frame cut at the end.
  constructed_frame ack = f;
  ack.frame_control = 0xd4;
  append(file, ack);
  EXPECT_FALSE(parse_picoscenes(file).frames.back().transmitter);
  EXPECT_FALSE(parse_picoscenes(file).frames.back().sequence);
  auto cut = file;
  cut.resize(cut.size() - 10);
  const auto q = parse_picoscenes(cut);
  EXPECT_EQ(q.frames.size(), 4u);
  EXPECT_EQ(q.report.dropped.at("truncated frame at the end of the file"), 1u);
  auto bad = file;
  bad[4] ^= 1;  // the first frame's magic
  EXPECT_EQ(parse_picoscenes(bad).report.dropped.at("not a PicoScenes frame (wrong magic); the rest of the file is unread"), 1u);
}

TEST(picoscenes_parse, frames_it_cannot_read_are_counted_by_reason) {
  std::vector<std::uint8_t> file;
  constructed_frame f;
  append(file, f);
  constructed_frame qca = f;
  qca.device = 0x9300;
  append(file, qca);
  constructed_frame v9 = f;
  v9.csi_version = 9;
  append(file, v9);
  constructed_frame he_mu = f;  // read, but no tone plan: counted at import
  he_mu.format = 4;
  append(file, he_mu);
  const auto p = parse_picoscenes(file);
  EXPECT_EQ(p.frames.size(), 2u);
  EXPECT_EQ(p.report.dropped.at("QCA9300 CSI (not read by csipos)"), 1u);
  EXPECT_EQ(p.report.dropped.at("CSI segment version 9 (not read)"), 1u);
  EXPECT_EQ(import_picoscenes_bytes(file, {}).report.dropped.at("packet format 4 20 MHz with 56 tones (not a tone plan csipos knows)"), 1u);
}

// An Intel 5300 frame through PicoScenes: the log tool's packed groups (the test writer's), the
// TX count from the data's length, [RX, TX, tone] after the RX permutation.
TEST(picoscenes_parse, intel5300_frames_unpack_as_the_log_tool_packs_them) {
  io::testing_support::bfee_record b;
  b.num_rx = 2;
  b.num_tx = 2;
  b.antenna_sel = 0b0001;  // perm (1, 0): raw RX 0 is antenna 1
  for (int i = 0; i < 2 * 30 * 4; ++i) b.raw_csi.push_back(static_cast<std::int8_t>(i % 97 - 48));
  std::vector<std::uint8_t> log;
  io::testing_support::append_intel5300_record(log, b);
  const auto reference = parse_intel5300(log).records.at(0);  // [Ntx, Nrx, 30]
  constructed_frame f;
  f.device = 0x5300;
  f.csi_version = 2;
  f.mvm_clock_us.reset();
  f.timestamp = 302584960555;
  f.tones = 30;
  f.num_tx = 1;  // PicoScenes' field; the data holds 2
  f.antenna_sel = b.antenna_sel;
  f.iwl5300_csi.assign(log.begin() + 3 + 20, log.end());
  std::vector<std::uint8_t> file;
  append(file, f);
  const auto p = parse_picoscenes(file);
  ASSERT_EQ(p.frames.size(), 1u) << p.report.summary();
  const auto& r = p.frames[0];
  EXPECT_EQ(r.num_tx, 2);
  EXPECT_EQ(r.num_tones, 30);
  for (std::size_t rx = 0; rx < 2; ++rx) {
    for (std::size_t tx = 0; tx < 2; ++tx) {
      for (std::size_t k = 0; k < 30; ++k) ASSERT_EQ(r.csi[(rx * 2 + tx) * 30 + k], reference.csi[(tx * 2 + rx) * 30 + k]);
    }
  }
  const auto c = import_picoscenes_bytes(file, {});
  ASSERT_EQ(c.num_rows(), 1u);
  EXPECT_EQ(c.numerology.num_subcarriers, 64);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 30u);
  EXPECT_DOUBLE_EQ(c.time_s[0], 302584.960555);  // RxSBasic's microseconds
  EXPECT_DOUBLE_EQ(c.numerology.carrier_hz, 5.18e9);
}

TEST(picoscenes_import, rows_on_the_format_grid_one_shape_one_carrier_kept) {
  std::vector<std::uint8_t> file;
  constructed_frame f;
  for (std::uint32_t i = 0; i < 3; ++i) {
    f.mvm_clock_us = 4294967000u + 200 * i;  // wraps between the second and third frame
    append(file, f);
  }
  constructed_frame legacy = f;
  legacy.format = 0;
  legacy.tones = 52;
  append(file, legacy);
  constructed_frame hop = f;
  hop.carrier_hz = 5200000000;
  append(file, hop);
  constructed_frame shifted = f;
  shifted.offset = 64;
  append(file, shifted);
  constructed_frame he = f;  // HE160 with the padded plan of firmware 67
  he.format = 3;
  he.cbw = 160;
  he.tones = 2020;
  he.num_rx = 1;
  append(file, he);
  const auto c = import_picoscenes_bytes(file, {});
  ASSERT_EQ(c.num_rows(), 3u) << c.report.summary();
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 52u);  // 56 less the 4 pilots
  EXPECT_NEAR(c.time_s[2] - c.time_s[0], 400e-6, 1e-9);
  EXPECT_EQ(c.csi[(4 * 2 + 1) * 1 + 0], cf32(1000, 0));  // tone k = 0 is subcarrier -28 (index 4), rx 1
  EXPECT_EQ(c.csi[(11 * 2 + 0) * 1 + 0], cf32{});       // k = 7 is the pilot -21
  EXPECT_EQ(c.report.dropped.at("another shape: 2 x 1 antennas, W = 64 (48 trained tones)"), 1u);
  EXPECT_EQ(c.report.dropped.at("another carrier: 5200 MHz"), 1u);
  EXPECT_EQ(c.report.dropped.at("tones shifted by a subcarrier offset (not read)"), 1u);
  EXPECT_EQ(c.report.dropped.at("another shape: 1 x 1 antennas, W = 2048 (1960 trained tones, 78.125 kHz apart)"), 1u);
  picoscenes_import_options o;
  o.shape.num_rx = 1;
  const auto h = import_picoscenes_bytes(file, o);
  ASSERT_EQ(h.num_rows(), 1u);
  // Entry 996 + 28 = 1024 is the first of the upper half, subcarrier +12 (index 1036).
  EXPECT_EQ(h.csi[1036], cf32(1024, -1024));
  EXPECT_EQ(h.csi[1024 - 12], cf32(995, -995));   // the last of the lower half, -12
  EXPECT_EQ(h.csi[1024 - 509], cf32(498, -498));  // past its gap at -514..-510
  o = {};
  o.source_mac = std::array<std::uint8_t, 6>{1, 2, 3, 4, 5, 6};
  EXPECT_EQ(import_picoscenes_bytes(file, o).report.dropped.at("other source MAC"), 6u);
  // A frame that records no carrier names no channel: counted, never a dataset at 0 Hz.
  std::vector<std::uint8_t> no_carrier;
  constructed_frame zero = f;
  zero.carrier_hz = 0;
  append(no_carrier, zero);
  const auto z = import_picoscenes_bytes(no_carrier, {});
  EXPECT_EQ(z.num_rows(), 0u);
  EXPECT_EQ(z.report.dropped.at("no carrier frequency (0 Hz) recorded"), 1u);
}

// The real AX200 capture (885 frames, two stations, 52-tone legacy and 56-tone HT frames mixed)
// and the Intel 5300 one (1 x 1, 2 x 1 and 2 x 2 frames): every value of every frame equals
// CSIKit's decoding, and so do its time stamps (the MVM clock; RxSBasic's for the 5300). CSIKit
// reads the MVM pilots as stored (zero); csipos leaves them untrained in the dataset.
TEST(picoscenes_fixture, every_frame_equals_the_reference) {
  CSIPOS_REQUIRE_FIXTURES();
  for (const char* name : {"picoscenes_ax200_example", "picoscenes_iwl5300_example"}) {
    SCOPED_TRACE(name);
    const auto path = fixtures_dir / "picoscenes" / (std::string(name) + ".csi");
    const auto ref_file = fixtures_dir / "picoscenes" / (std::string(name) + ".csikit.h5");
    const auto parsed = parse_picoscenes(io::read_file_bytes(path));
    const auto times = io::testing_support::read_golden_real(ref_file, "timestamps");
    ASSERT_EQ(parsed.frames.size(), times.size());
    EXPECT_EQ(parsed.report.num_dropped(), 0u);
    const auto t0 = [&](const picoscenes_frame& f) {
      return f.mvm_clock_us ? static_cast<double>(*f.mvm_clock_us) * 1e-6 : static_cast<double>(f.timestamp) * 1e-6;
    };
    for (std::size_t f = 0; f < parsed.frames.size(); ++f) EXPECT_NEAR(t0(parsed.frames[f]) - t0(parsed.frames[0]), times[f], 1e-6);
    std::size_t compared = 0;
    for (const auto& group : io::testing_support::golden_groups(ref_file)) {
      if (group.rfind("shape_", 0) != 0) continue;
      const auto ref = io::testing_support::read_golden_complex(ref_file, group + "/csi");
      const auto index = io::testing_support::read_golden_real(ref_file, group + "/frame_index");
      const std::size_t k_count = ref.dims[1], mr = ref.dims[2], mt = ref.dims[3];
      for (std::size_t n = 0; n < index.size(); ++n) {
        const auto& r = parsed.frames.at(static_cast<std::size_t>(index[n]));
        ASSERT_EQ(static_cast<std::size_t>(r.num_tones), k_count);
        ASSERT_EQ(static_cast<std::size_t>(r.num_rx), mr);
        ASSERT_EQ(static_cast<std::size_t>(r.num_tx), mt);
        for (std::size_t k = 0; k < k_count; ++k) {
          for (std::size_t rx = 0; rx < mr; ++rx) {
            for (std::size_t tx = 0; tx < mt; ++tx) {
              const auto got = r.csi[(rx * mt + tx) * k_count + k];
              ASSERT_EQ(std::complex<double>(got.real(), got.imag()), ref.values[((n * k_count + k) * mr + rx) * mt + tx])
                  << group << " frame " << index[n] << " tone " << k << " rx " << rx << " tx " << tx;
              ++compared;
            }
          }
        }
      }
    }
    EXPECT_GT(compared, 0u);
  }
  // The dataset side: the dominant shapes, every other frame counted.
  const auto ax = import_picoscenes(fixtures_dir / "picoscenes" / "picoscenes_ax200_example.csi", {});
  EXPECT_EQ(ax.num_rows(), 778u);
  EXPECT_EQ(ax.report.dropped.at("another shape: 2 x 1 antennas, W = 64 (48 trained tones)"), 107u);
  EXPECT_DOUBLE_EQ(ax.numerology.carrier_hz, 2.412e9);
  picoscenes_import_options o;
  o.source_mac = std::array<std::uint8_t, 6>{0xd0, 0x6e, 0xde, 0x27, 0x6b, 0x63};  // the other station
  const auto other = import_picoscenes(fixtures_dir / "picoscenes" / "picoscenes_ax200_example.csi", o);
  EXPECT_EQ(other.num_rows(), 92u);  // its legacy frames outnumber its HT ones
  EXPECT_EQ(other.report.dropped.at("other source MAC"), 715u);
  const auto iwl = import_picoscenes(fixtures_dir / "picoscenes" / "picoscenes_iwl5300_example.csi", {});
  EXPECT_EQ(iwl.num_rows(), 99u);
  EXPECT_EQ(iwl.report.dropped.at("another shape: 2 x 2 antennas, W = 64 (30 trained tones)"), 12u);
  EXPECT_EQ(iwl.report.dropped.at("another shape: 1 x 1 antennas, W = 64 (30 trained tones)"), 1u);
}


// Live input: frames cut from a stream; the decoder keeps the networks' grid and carrier only,
// and takes each frame's 802.11 sequence number.
TEST(picoscenes_records, a_stream_decodes_onto_the_networks_grid_only) {
  std::vector<std::uint8_t> file;
  constructed_frame f;
  append(file, f);
  constructed_frame hop = f;
  hop.carrier_hz = 5200000000;
  append(file, hop);
  constructed_frame legacy = f;
  legacy.format = 0;
  legacy.tones = 52;
  append(file, legacy);
  const auto imported = import_picoscenes_bytes(std::span(file).first(record_length(record_format::picoscenes, file)), {});
  ASSERT_EQ(imported.num_rows(), 1u);
  record_decoder decoder(record_format::picoscenes, imported.numerology, 2, 1);
  std::size_t at = 0, rows = 0;
  while (at < file.size()) {
    const auto n = record_length(record_format::picoscenes, std::span(file).subspan(at));
    ASSERT_GT(n, 0u);
    if (const auto row = decoder.decode(std::span(file).subspan(at, n), 1.0)) {
      EXPECT_EQ(row->sequence, 0x123);
      EXPECT_TRUE(std::equal(row->csi.begin(), row->csi.end(), imported.csi.begin()));
      ++rows;
    }
    at += n;
  }
  EXPECT_EQ(rows, 1u);
  EXPECT_EQ(decoder.report().dropped.at("another carrier: 5200 MHz (the networks': 5180 MHz)"), 1u);
  EXPECT_EQ(decoder.report().num_dropped(), 2u);
  EXPECT_EQ(record_length(record_format::picoscenes, std::span(file).first(10)), 0u);
  auto bad = file;
  bad[5] ^= 1;
  EXPECT_THROW(record_length(record_format::picoscenes, bad), error);
}

}  // namespace
}  // namespace csipos::capture
