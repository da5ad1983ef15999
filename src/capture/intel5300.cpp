// SPDX-License-Identifier: MIT
#include "csipos/capture/intel5300.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/wrapping_clock.h"

#include <algorithm>
#include <string>
#include <tuple>
#include <cmath>

namespace csipos::capture {

namespace {

// One bfee record body (after the code byte); empty optional with a reason when malformed.
std::optional<intel5300_record> parse_bfee(std::span<const std::uint8_t> b, import_report& report) {
  if (b.size() < 20) {
    report.drop("truncated beamforming record");
    return std::nullopt;
  }
  intel5300_record r;
  r.timestamp_low = static_cast<std::uint32_t>(b[0] | (b[1] << 8) | (b[2] << 16)) | (static_cast<std::uint32_t>(b[3]) << 24);
  r.bfee_count = static_cast<std::uint16_t>(b[4] | (b[5] << 8));
  r.num_rx = b[8];
  r.num_tx = b[9];
  r.rssi_a = b[10];
  r.rssi_b = b[11];
  r.rssi_c = b[12];
  r.noise = static_cast<std::int8_t>(b[13]);
  r.agc = b[14];
  r.antenna_sel = b[15];
  const std::size_t len = static_cast<std::size_t>(b[16] | (b[17] << 8));
  r.rate = static_cast<std::uint16_t>(b[18] | (b[19] << 8));
  if (r.num_rx < 1 || r.num_rx > 3 || r.num_tx < 1 || r.num_tx > 3) {
    report.drop("antenna counts outside 1..3");
    return std::nullopt;
  }
  const std::size_t calc_len = intel5300_csi_bytes(r.num_rx, r.num_tx);
  if (len != calc_len || b.size() < 20 + calc_len) {
    report.drop("CSI length does not match the antenna counts");
    return std::nullopt;
  }
  r.perm = {r.antenna_sel & 0x3, (r.antenna_sel >> 2) & 0x3, (r.antenna_sel >> 4) & 0x3};
  r.csi = unpack_intel5300_csi(b.subspan(20, calc_len), r.num_rx, r.num_tx, r.antenna_sel);
  return r;
}

double dbinv(double x) { return std::pow(10.0, x / 10.0); }

}  // namespace

ofdm_numerology intel5300_numerology(bool ht40, double carrier_hz) {
  ofdm_numerology n;
  const int w = ht40 ? 128 : 64;
  n.bandwidth_hz = ht40 ? 40e6 : 20e6;
  n.carrier_hz = carrier_hz;
  n.num_subcarriers = w;
  n.subcarrier_spacing_hz = 312.5e3;
  for (const int s : intel5300_subcarriers(ht40)) n.used_subcarriers.push_back(subcarrier_index(s, w));
  // C <= |Omega| (30 trained tones): W/4 = 16 at 20 MHz; 30 instead of 32 at 40 MHz.
  n.cp_length = std::min(w / 4, 30);
  return n;
}

std::size_t intel5300_csi_bytes(int num_rx, int num_tx) {
  return (30 * (static_cast<std::size_t>(num_rx * num_tx) * 8 * 2 + 3) + 7) / 8;
}

std::vector<cf32> unpack_intel5300_csi(std::span<const std::uint8_t> payload, int num_rx, int num_tx, std::uint8_t antenna_sel) {
  const std::size_t pairs = static_cast<std::size_t>(num_rx * num_tx), calc_len = intel5300_csi_bytes(num_rx, num_tx);
  if (num_rx < 1 || num_rx > 3 || num_tx < 1 || num_tx > 3 || payload.size() < calc_len) {
    raise("intel 5300 CSI of {} x {} antennas needs {} bytes; {} given", num_rx, num_tx, calc_len, payload.size());
  }
  const std::array<int, 3> perm{antenna_sel & 0x3, (antenna_sel >> 2) & 0x3, (antenna_sel >> 4) & 0x3};
  // read_bf_file.m: csi(:, perm(1:Nrx), :) = csi(:, 1:Nrx, :) - only when perm is a
  // permutation of 0..Nrx-1 (it warns and leaves the CSI alone otherwise).
  bool valid_perm = true;
  if (num_rx > 1) {
    std::array<int, 3> seen{};
    for (int j = 0; j < num_rx; ++j) {
      if (perm[static_cast<std::size_t>(j)] >= num_rx || seen[static_cast<std::size_t>(perm[static_cast<std::size_t>(j)])]++) valid_perm = false;
    }
  }
  const auto ntx = static_cast<std::size_t>(num_tx), nrx = static_cast<std::size_t>(num_rx);
  std::array<std::size_t, 3> to_rx{0, 1, 2};  // raw RX index -> RX index after the permutation
  if (num_rx > 1 && valid_perm) {
    for (std::size_t rx = 0; rx < nrx; ++rx) to_rx[rx] = static_cast<std::size_t>(perm[rx]);
  }
  // Decoded straight into place: pair j of group i is (rx, tx) = (j / Ntx, j % Ntx), tx fastest
  // (read_bfee.c order); the output is [Ntx, Nrx, 30] with RX permuted.
  std::vector<cf32> csi(30 * pairs);
  const auto byte = [&](std::size_t at) -> unsigned {
    // The last pair may read one byte past the data: inside the record (calc_len rounds up)
    // except for the very last bit group, so guard the access.
    return at < calc_len ? payload[at] : 0u;
  };
  std::size_t index = 0;
  for (std::size_t i = 0; i < 30; ++i) {
    index += 3;
    const std::size_t rem = index % 8;
    for (std::size_t j = 0; j < pairs; ++j) {
      const auto re = static_cast<std::int8_t>(static_cast<std::uint8_t>((byte(index / 8) >> rem) | (byte(index / 8 + 1) << (8 - rem))));
      const auto im = static_cast<std::int8_t>(static_cast<std::uint8_t>((byte(index / 8 + 1) >> rem) | (byte(index / 8 + 2) << (8 - rem))));
      const std::size_t rx = j / ntx, tx = j % ntx;
      csi[(tx * nrx + to_rx[rx]) * 30 + i] = {static_cast<float>(re), static_cast<float>(im)};
      index += 16;
    }
  }
  return csi;
}

std::vector<std::complex<double>> intel5300_scaled_csi(const intel5300_record& r) {
  double rssi_mag = 0.0;
  for (const auto v : {r.rssi_a, r.rssi_b, r.rssi_c}) {
    if (v != 0) rssi_mag += dbinv(v);
  }
  const double total_rss_db = 10.0 * std::log10(rssi_mag) - 44.0 - r.agc;
  double csi_pwr = 0.0;
  for (const auto& c : r.csi) csi_pwr += std::norm(std::complex<double>(c));
  const double scale = dbinv(total_rss_db) / (csi_pwr / 30.0);
  const double noise_db = r.noise == -127 ? -92.0 : static_cast<double>(r.noise);
  const double total_noise = dbinv(noise_db) + scale * r.num_rx * r.num_tx;
  double gain = std::sqrt(scale / total_noise);
  if (r.num_tx == 2) gain *= std::sqrt(2.0);
  if (r.num_tx == 3) gain *= std::sqrt(dbinv(4.5));
  std::vector<std::complex<double>> out(r.csi.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::complex<double>(r.csi[i]) * gain;
  return out;
}

intel5300_parse parse_intel5300(std::span<const std::uint8_t> b) {
  intel5300_parse out;
  std::size_t at = 0;
  while (at < b.size()) {
    if (b.size() - at < 3) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    const std::size_t field_len = static_cast<std::size_t>((b[at] << 8) | b[at + 1]);
    const std::uint8_t code = b[at + 2];
    ++out.report.packets_read;
    if (field_len < 1) {
      out.report.drop("zero-length record");
      at += 3;
      continue;
    }
    if (b.size() - at - 2 < field_len) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    const auto body = b.subspan(at + 3, field_len - 1);
    at += 2 + field_len;
    if (code != 0xbb) {
      out.report.drop("not a beamforming record");
      continue;
    }
    if (auto r = parse_bfee(body, out.report)) out.records.push_back(std::move(*r));
  }
  return out;
}

std::array<int, 30> intel5300_subcarriers(bool ht40) {
  std::array<int, 30> s{};
  if (ht40) {
    for (int i = 0; i < 15; ++i) s[static_cast<std::size_t>(i)] = -58 + 4 * i;       // -58 .. -2
    for (int i = 0; i < 15; ++i) s[static_cast<std::size_t>(15 + i)] = 2 + 4 * i;    // 2 .. 58
  } else {
    for (int i = 0; i < 14; ++i) s[static_cast<std::size_t>(i)] = -28 + 2 * i;       // -28 .. -2
    s[14] = -1;
    for (int i = 0; i < 14; ++i) s[static_cast<std::size_t>(15 + i)] = 1 + 2 * i;    // 1 .. 27
    s[29] = 28;
  }
  return s;
}

namespace {

// The grid of a record: 30 groups of 20 MHz (W = 64) or 40 MHz (W = 128).

capture_shape shape_of(const intel5300_record& r) {
  const auto n = intel5300_numerology(r.ht40(), 5.18e9);
  return {.num_subcarriers = n.num_subcarriers, .used_subcarriers = n.used_subcarriers, .num_rx = r.num_rx, .num_tx = r.num_tx,
          .subcarrier_spacing_hz = n.subcarrier_spacing_hz};
}

}  // namespace

csi_capture import_intel5300_bytes(std::span<const std::uint8_t> bytes, const intel5300_import_options& o) {
  // The channel sets the carrier the log does not record: one outside Wi-Fi's would label every
  // row with a frequency no 5300 tunes to.
  if (o.channel < 1 || o.channel > 196) raise("intel5300 channel = {}; must be a Wi-Fi channel, 1..196", o.channel);
  auto parsed = parse_intel5300(bytes);
  csi_capture c;
  c.report = parsed.report;
  // Even with no record, the log's grid and carrier as far as the options say (20 MHz, --channel),
  // not another format's defaults.
  c.numerology = intel5300_numerology(false, wifi_channel_frequency_hz(o.channel));
  if (parsed.records.empty()) return c;
  // The shape kept: the most frequent (or the selected) of the log's. Counted per (RX, TX, 40 MHz),
  // so a record costs a comparison of three numbers, not a shape's tone list.
  const auto key_of = [](const intel5300_record& r) { return std::tuple(r.num_rx, r.num_tx, r.ht40()); };
  std::vector<std::tuple<int, int, bool>> keys;
  std::vector<std::pair<capture_shape, std::size_t>> shapes;  // [key]
  for (const auto& r : parsed.records) {
    const auto it = std::find(keys.begin(), keys.end(), key_of(r));
    if (it != keys.end()) {
      ++shapes[static_cast<std::size_t>(it - keys.begin())].second;
    } else {
      keys.push_back(key_of(r));
      shapes.emplace_back(shape_of(r), 1);
    }
  }
  const auto kept = select_shape(shapes, o.shape);
  if (!kept) {
    for (const auto& [shape, frames] : shapes) c.report.drop(other_shape_reason(shape), frames);
    return c;
  }
  const auto index_of = [&](const intel5300_record& r) {
    return static_cast<std::size_t>(std::find(keys.begin(), keys.end(), key_of(r)) - keys.begin());
  };
  std::vector<std::string> reasons;  // [key], formatted once
  std::size_t kept_key = 0;
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    reasons.push_back(other_shape_reason(shapes[k].first));
    if (shapes[k].first == *kept) kept_key = k;
  }
  const auto first = std::find_if(parsed.records.begin(), parsed.records.end(), [&](const auto& r) { return index_of(r) == kept_key; });
  c.num_rx = first->num_rx;
  c.num_tx = first->num_tx;
  const bool ht40 = first->ht40();
  const int w = ht40 ? 128 : 64;
  c.numerology = intel5300_numerology(ht40, wifi_channel_frequency_hz(o.channel));
  const auto subs = intel5300_subcarriers(ht40);
  const std::size_t mr = static_cast<std::size_t>(c.num_rx), mt = static_cast<std::size_t>(c.num_tx);
  wrapping_clock nic_clock;
  for (const auto& r : parsed.records) {
    if (const auto k = index_of(r); k != kept_key) {
      c.report.drop(reasons[k]);
      continue;
    }
    // A record of zeros has no channel, and get_scaled_csi's scale divides by its power (NaN).
    if (std::all_of(r.csi.begin(), r.csi.end(), [](const cf32 v) { return v == cf32{}; })) {
      c.report.drop("zero CSI (every value 0)");
      continue;
    }
    c.time_s.push_back(1e-6 * nic_clock.next(r.timestamp_low));
    std::vector<std::complex<double>> values;
    if (o.raw) {
      values.assign(r.csi.begin(), r.csi.end());
    } else {
      values = intel5300_scaled_csi(r);
    }
    const std::size_t row0 = c.csi.size();
    c.csi.resize(row0 + static_cast<std::size_t>(w) * mr * mt);
    for (std::size_t g = 0; g < 30; ++g) {
      const auto i = static_cast<std::size_t>(subcarrier_index(subs[g], w));
      for (std::size_t rx = 0; rx < mr; ++rx) {
        for (std::size_t tx = 0; tx < mt; ++tx) {
          c.csi[row0 + (i * mr + rx) * mt + tx] = cf32(values[(tx * mr + rx) * 30 + g]);
        }
      }
    }
    ++c.report.rows_kept;
  }
  return c;
}

csi_capture import_intel5300(const std::filesystem::path& path, const intel5300_import_options& options) {
  return import_intel5300_bytes(io::read_file_bytes(path), options);
}

}  // namespace csipos::capture
