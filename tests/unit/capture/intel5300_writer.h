// SPDX-License-Identifier: MIT
// A small writer of Intel 5300 (Linux 802.11n CSI Tool) log files, the inverse of the parser:
// the importer tests build captures with it so they run where the real reference captures
// are absent. Layout (read_bfee.c): a 2-byte big-endian field length, the code 0xbb, a 20-byte
// little-endian header, then per tone group 3 padding bits and 16 bits (re, im as int8) per
// (rx, tx) pair, tx fastest, packed least-significant bit first.
#pragma once

#include "csipos/capture/intel5300.h"

#include <cstdint>
#include <vector>

namespace csipos::io::testing_support {

/// One beamforming record as the NIC writes it: `raw_csi` holds 30 x (Nrx x Ntx) (re, im) pairs
/// in file order (group, then pair j = rx * Ntx + tx), before the RX permutation.
struct bfee_record {
  std::uint32_t timestamp_low = 0;
  std::uint16_t bfee_count = 0;
  std::uint8_t num_rx = 3, num_tx = 2;
  std::uint8_t rssi_a = 40, rssi_b = 38, rssi_c = 36;
  std::int8_t noise = -92;
  std::uint8_t agc = 30, antenna_sel = 0b100100;  // perm (0, 1, 2)
  std::uint16_t rate = 0x4101;
  std::vector<std::int8_t> raw_csi;  // 2 x 30 x Nrx x Ntx
};

/// Appends the file bytes of `r` to `out`.
inline void append_intel5300_record(std::vector<std::uint8_t>& out, const bfee_record& r) {
  const std::size_t pairs = static_cast<std::size_t>(r.num_rx) * r.num_tx;
  const std::size_t csi_len = (30 * (pairs * 16 + 3) + 7) / 8;
  std::vector<std::uint8_t> body(20 + csi_len, 0);
  const auto put = [&](std::size_t at, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) body[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  put(0, r.timestamp_low, 4);
  put(4, r.bfee_count, 2);
  body[8] = r.num_rx, body[9] = r.num_tx;
  body[10] = r.rssi_a, body[11] = r.rssi_b, body[12] = r.rssi_c;
  body[13] = static_cast<std::uint8_t>(r.noise);
  body[14] = r.agc, body[15] = r.antenna_sel;
  put(16, csi_len, 2);
  put(18, r.rate, 2);
  std::size_t bit = 0, value = 0;
  const auto put_bits = [&](std::uint8_t v) {
    for (int k = 0; k < 8; ++k, ++bit) {
      if ((v >> k) & 1u) body[20 + bit / 8] |= static_cast<std::uint8_t>(1u << (bit % 8));
    }
  };
  for (std::size_t group = 0; group < 30; ++group) {
    bit += 3;
    for (std::size_t j = 0; j < 2 * pairs; ++j) put_bits(static_cast<std::uint8_t>(r.raw_csi.at(value++)));
  }
  const std::size_t field_len = 1 + body.size();
  out.push_back(static_cast<std::uint8_t>(field_len >> 8));
  out.push_back(static_cast<std::uint8_t>(field_len & 0xff));
  out.push_back(0xbb);
  out.insert(out.end(), body.begin(), body.end());
}

}  // namespace csipos::capture::testing_support
