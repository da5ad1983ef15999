// SPDX-License-Identifier: MIT
#include "csipos/capture/nexmon_encode.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace csipos::capture {
namespace {

// Sign/magnitude I and Q sharing one two's-complement exponent: the smallest exponent at which
// the larger magnitude still fits in mag_bits (the finest grid, so the nearest value), clamped
// to the field's range; magnitudes rounded to nearest and saturated.
template <int sign_i, int mag_i, int sign_q, int mag_q, int mag_bits, int exp_bits>
std::uint32_t packed_float(cf32 v) {
  constexpr int max_mag = (1 << mag_bits) - 1, min_exp = -(1 << (exp_bits - 1)), max_exp = (1 << (exp_bits - 1)) - 1;
  const double i = v.real(), q = v.imag();
  const double m = std::max(std::abs(i), std::abs(q));
  int e = min_exp;
  if (m > 0.0 && std::isfinite(m)) {
    int k = 0;
    std::frexp(m, &k);  // m = f 2^k, f in [0.5, 1): m / 2^(k - mag_bits) in [2^(mag_bits-1), 2^mag_bits)
    e = std::clamp(k - mag_bits, min_exp, max_exp);
    if (e < max_exp && std::nearbyint(std::ldexp(m, -e)) > max_mag) ++e;  // rounding reached 2^mag_bits
  } else if (!std::isfinite(m)) {
    e = max_exp;
  }
  const auto mag = [&](double x) {
    const double r = std::nearbyint(std::ldexp(std::abs(x), -e));
    return static_cast<std::uint32_t>(std::isfinite(r) ? std::min<double>(r, max_mag) : max_mag);
  };
  const std::uint32_t exp_field = static_cast<std::uint32_t>(e) & ((1u << exp_bits) - 1u);
  return (static_cast<std::uint32_t>(std::signbit(i)) << sign_i) | (mag(i) << mag_i) |
         (static_cast<std::uint32_t>(std::signbit(q)) << sign_q) | (mag(q) << mag_q) | exp_field;
}

std::uint16_t int16_of(float x) {
  const float r = std::nearbyint(std::clamp(x, -32768.0f, 32767.0f));
  return static_cast<std::uint16_t>(static_cast<std::int16_t>(std::isnan(r) ? 0.0f : r));
}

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

}  // namespace

std::uint32_t encode_nexmon_float_4366c0(cf32 value) { return packed_float<29, 18, 17, 6, 11, 6>(value); }
std::uint32_t encode_nexmon_float_4358(cf32 value) { return packed_float<22, 14, 13, 5, 8, 5>(value); }

std::uint16_t nexmon_chanspec(int channel, double bandwidth_hz) {
  if (channel < 0 || channel > 255) raise("Nexmon chanspec: channel {} is not 0..255", channel);
  int code = 0;
  for (const auto& [bw, c] : {std::pair{20e6, 2}, {40e6, 3}, {80e6, 4}, {160e6, 5}}) {
    if (bandwidth_hz == bw) code = c;
  }
  if (code == 0) raise("Nexmon chanspec: bandwidth {} MHz is not 20, 40, 80 or 160", bandwidth_hz / 1e6);
  return static_cast<std::uint16_t>(channel | (code << 11));
}

std::vector<std::uint8_t> encode_nexmon_payload(const nexmon_header& h, std::span<const cf32> csi, const nexmon_options& o) {
  if (h.generation != 2) raise("Nexmon payload: generation {}; only new-firmware (2) headers are written", h.generation);
  if (h.core < 0 || h.core > 7 || h.stream < 0 || h.stream > 7)
    raise("Nexmon payload: core {} / stream {} outside 0..7", h.core, h.stream);
  if (h.sequence > 4095 || h.fragment > 15) raise("Nexmon payload: sequence {} / fragment {} beyond 4095 / 15", h.sequence, h.fragment);
  if (h.rssi_dbm && (*h.rssi_dbm < -128 || *h.rssi_dbm > 127)) raise("Nexmon payload: RSSI {} dBm outside -128..127", *h.rssi_dbm);
  std::vector<std::uint8_t> b;
  b.reserve(18 + 4 * csi.size());
  put16(b, 0x1111);
  b.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(h.rssi_dbm.value_or(0))));
  b.push_back(h.frame_control);
  b.insert(b.end(), h.source_mac.begin(), h.source_mac.end());
  put16(b, static_cast<std::uint16_t>((h.sequence << 4) | (h.fragment & 0xf)));
  const auto core = static_cast<std::uint16_t>(h.core), stream = static_cast<std::uint16_t>(h.stream);
  put16(b, o.chip == nexmon_chip::bcm4366c0 ? static_cast<std::uint16_t>(core << 8 | stream << 11)
                                            : static_cast<std::uint16_t>(core | stream << 3));
  put16(b, h.chanspec);
  put16(b, h.chip_id);
  // The decoder's own rule for NFFT (64 tones per 20 MHz), so what is written is what it reads.
  const int code = (h.chanspec & 0x3800) >> 11;
  if (code < 2 || code > 5) raise("Nexmon payload: chanspec 0x{:04x} has no 20/40/80/160 MHz code", h.chanspec);
  const std::size_t nfft = std::size_t{64} << (code - 2);
  if (csi.size() != nfft) raise("Nexmon payload: {} CSI values for a {}-point FFT", csi.size(), nfft);
  for (const cf32 v : csi) {
    switch (o.chip) {
      case nexmon_chip::bcm4339:
      case nexmon_chip::bcm43455c0: {
        const std::uint16_t i = int16_of(v.real()), q = int16_of(v.imag());
        put16(b, o.q_before_i ? q : i);
        put16(b, o.q_before_i ? i : q);
        break;
      }
      case nexmon_chip::bcm4358: put32(b, encode_nexmon_float_4358(v)); break;
      case nexmon_chip::bcm4366c0: put32(b, encode_nexmon_float_4366c0(v)); break;
    }
  }
  return b;
}

std::vector<std::vector<std::uint8_t>> encode_nexmon_row(std::span<const cf32> csi, int num_rx, int num_tx, nexmon_header h,
                                                         const nexmon_options& o) {
  if (num_rx < 1 || num_tx < 1 || csi.size() % static_cast<std::size_t>(num_rx * num_tx) != 0) {
    raise("Nexmon row: {} CSI values are not W x {} x {}", csi.size(), num_rx, num_tx);
  }
  const auto mr = static_cast<std::size_t>(num_rx), mt = static_cast<std::size_t>(num_tx);
  const std::size_t w = csi.size() / (mr * mt);
  std::vector<cf32> raw(w);
  std::vector<std::vector<std::uint8_t>> out;
  out.reserve(mr * mt);
  for (std::size_t r = 0; r < mr; ++r) {
    for (std::size_t t = 0; t < mt; ++t) {
      // Centred index i holds subcarrier i - W/2: raw word k = (i + W/2) mod W (fftshift back).
      for (std::size_t i = 0; i < w; ++i) raw[(i + w / 2) % w] = csi[(i * mr + r) * mt + t];
      h.core = static_cast<int>(r), h.stream = static_cast<int>(t);
      out.push_back(encode_nexmon_payload(h, raw, o));
    }
  }
  return out;
}

std::vector<std::uint8_t> nexmon_udp_frame(std::span<const std::uint8_t> payload) {
  if (payload.size() > 65535 - 28) raise("Nexmon UDP frame: a {}-byte payload does not fit a datagram", payload.size());
  std::vector<std::uint8_t> f;
  f.reserve(42 + payload.size());
  for (int i = 0; i < 6; ++i) f.push_back(0xff);                         // destination: broadcast
  for (const char x : {'N', 'E', 'X', 'M', 'O', 'N'}) f.push_back(static_cast<std::uint8_t>(x));  // source "NEXMON"
  put16be(f, 0x0800);
  const auto ip_len = static_cast<std::uint16_t>(20 + 8 + payload.size());
  f.push_back(0x45), f.push_back(0);
  put16be(f, ip_len);
  put16be(f, 0), put16be(f, 0x4000);  // identification, don't fragment
  f.push_back(1), f.push_back(17);    // TTL, UDP
  put16be(f, 0);                      // header checksum, filled below
  for (int i = 0; i < 4; ++i) f.push_back(10);
  for (int i = 0; i < 4; ++i) f.push_back(255);
  std::uint32_t sum = 0;
  for (std::size_t k = 14; k < 34; k += 2) sum += static_cast<std::uint32_t>(f[k] << 8 | f[k + 1]);
  while (sum >> 16) sum = (sum & 0xffff) + (sum >> 16);
  const auto checksum = static_cast<std::uint16_t>(~sum);
  f[24] = static_cast<std::uint8_t>(checksum >> 8), f[25] = static_cast<std::uint8_t>(checksum & 0xff);
  put16be(f, 5500), put16be(f, 5500);
  put16be(f, static_cast<std::uint16_t>(8 + payload.size())), put16be(f, 0);  // no UDP checksum
  f.insert(f.end(), payload.begin(), payload.end());
  return f;
}

pcap_writer::pcap_writer() {
  put32(bytes_, 0xa1b2c3d4);  // microsecond stamps, little-endian
  put16(bytes_, 2), put16(bytes_, 4);
  put32(bytes_, 0), put32(bytes_, 0);
  put32(bytes_, 262144), put32(bytes_, 1);  // snap length, LINKTYPE_ETHERNET
}

void pcap_writer::add(double time_s, std::span<const std::uint8_t> frame) {
  if (!(time_s >= 0.0) || time_s >= 4294967296.0) raise("pcap record: time {} s is outside 0..2^32", time_s);
  auto usec = static_cast<std::uint64_t>(std::llround(time_s * 1e6));
  put32(bytes_, static_cast<std::uint32_t>(usec / 1000000));
  put32(bytes_, static_cast<std::uint32_t>(usec % 1000000));
  put32(bytes_, static_cast<std::uint32_t>(frame.size()));
  put32(bytes_, static_cast<std::uint32_t>(frame.size()));
  bytes_.insert(bytes_.end(), frame.begin(), frame.end());
}

void pcap_writer::write(const std::filesystem::path& path) const {
  io::write_text_file(path, std::string(bytes_.begin(), bytes_.end()));
}

}  // namespace csipos::capture
