// SPDX-License-Identifier: MIT
#include "csipos/io/nexmon.h"

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace csipos::io {

std::string to_string(nexmon_chip chip) {
  switch (chip) {
    case nexmon_chip::bcm4339: return "4339";
    case nexmon_chip::bcm43455c0: return "43455c0";
    case nexmon_chip::bcm4358: return "4358";
    case nexmon_chip::bcm4366c0: return "4366c0";
  }
  return "?";
}

nexmon_chip nexmon_chip_from_string(const std::string& name) {
  for (const auto c : {nexmon_chip::bcm4339, nexmon_chip::bcm43455c0, nexmon_chip::bcm4358, nexmon_chip::bcm4366c0}) {
    if (name == to_string(c) || name == "bcm" + to_string(c)) return c;
  }
  raise("unknown Nexmon chip '{}'; must be 4339, 43455c0, 4358 or 4366c0", name);
}

namespace {

// Packed float: sign/magnitude for I and Q sharing one two's-complement exponent.
cf32 packed_float(std::uint32_t w, int sign_i, int mag_i, int sign_q, int mag_q, int mag_bits, int exp_bits) {
  const std::uint32_t mag_mask = (1u << mag_bits) - 1u, exp_mask = (1u << exp_bits) - 1u;
  int e = static_cast<int>(w & exp_mask);
  if (e >= (1 << (exp_bits - 1))) e -= 1 << exp_bits;
  auto i = static_cast<float>(std::ldexp(static_cast<double>((w >> mag_i) & mag_mask), e));
  auto q = static_cast<float>(std::ldexp(static_cast<double>((w >> mag_q) & mag_mask), e));
  if ((w >> sign_i) & 1u) i = -i;
  if ((w >> sign_q) & 1u) q = -q;
  return {i, q};
}

std::uint16_t le16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

double bandwidth_of(std::uint16_t chanspec) {
  switch ((chanspec & 0x3800) >> 11) {
    case 2: return 20e6;
    case 3: return 40e6;
    case 4: return 80e6;
    case 5: return 160e6;
    default: return 0.0;
  }
}

}  // namespace

cf32 decode_nexmon_float_4366c0(std::uint32_t word) { return packed_float(word, 29, 18, 17, 6, 11, 6); }
cf32 decode_nexmon_float_4358(std::uint32_t word) { return packed_float(word, 22, 14, 13, 5, 8, 5); }

nexmon_decode_result decode_nexmon_payload(std::span<const std::uint8_t> payload, const nexmon_options& o) {
  nexmon_decode_result r;
  const std::uint8_t* p = payload.data();
  std::size_t n = payload.size(), at = 0;
  nexmon_header h;
  if (n >= 4 && le32(p) == 0x11111111u) {
    h.generation = 1;
    at = 4;
  } else if (n >= 4 && le16(p) == 0x1111u) {
    h.generation = 2;
    h.rssi_dbm = static_cast<std::int8_t>(p[2]);
    h.frame_control = p[3];
    at = 4;
  } else {
    r.skip_reason = "no Nexmon magic";
    return r;
  }
  if (n < at + 14) {
    r.skip_reason = "truncated header";
    return r;
  }
  std::memcpy(h.source_mac.data(), p + at, 6);
  const std::uint16_t seq = le16(p + at + 6), core_stream = le16(p + at + 8);
  h.sequence = static_cast<std::uint16_t>(seq >> 4);
  h.fragment = static_cast<std::uint16_t>(seq & 0xf);
  if (o.chip == nexmon_chip::bcm4366c0) {
    h.core = (core_stream >> 8) & 7;
    h.stream = (core_stream >> 11) & 7;
  } else {
    h.core = core_stream & 7;
    h.stream = (core_stream >> 3) & 7;
  }
  h.chanspec = le16(p + at + 10);
  h.chip_id = le16(p + at + 12);
  h.channel = h.chanspec & 0xff;
  h.bandwidth_hz = bandwidth_of(h.chanspec);
  at += 14;
  const std::size_t words = (n - at) / 4;
  // NFFT follows from the bandwidth (3.2 us symbols: 64 tones per 20 MHz); the payload must hold
  // exactly that many words - a shorter one is truncated, a longer one is not this format.
  if (h.bandwidth_hz == 0.0) {
    r.skip_reason = "unknown bandwidth in chanspec";
    return r;
  }
  const auto nfft = static_cast<std::size_t>(h.bandwidth_hz / 20e6 * 64);
  if (words < nfft) {
    r.skip_reason = "truncated CSI";
    return r;
  }
  if (words > nfft) {
    r.skip_reason = "CSI longer than the bandwidth's FFT";
    return r;
  }
  nexmon_frame f;
  f.csi.resize(nfft);
  const std::uint8_t* w = p + at;
  for (std::size_t k = 0; k < nfft; ++k, w += 4) {
    switch (o.chip) {
      case nexmon_chip::bcm4339:
      case nexmon_chip::bcm43455c0: {
        const auto a = static_cast<float>(static_cast<std::int16_t>(le16(w)));
        const auto b = static_cast<float>(static_cast<std::int16_t>(le16(w + 2)));
        f.csi[k] = o.q_before_i ? cf32(b, a) : cf32(a, b);
        break;
      }
      case nexmon_chip::bcm4358: f.csi[k] = decode_nexmon_float_4358(le32(w)); break;
      case nexmon_chip::bcm4366c0: f.csi[k] = decode_nexmon_float_4366c0(le32(w)); break;
    }
  }
  f.header = h;
  r.frame = std::move(f);
  return r;
}

std::string mac_to_string(const std::array<std::uint8_t, 6>& mac) {
  return fmt::format("{:02x}:{:02x}:{:02x}:{:02x}:{:02x}:{:02x}", mac[0], mac[1], mac[2], mac[3], mac[4], mac[5]);
}

std::array<std::uint8_t, 6> mac_from_string(const std::string& text) {
  std::array<std::uint8_t, 6> mac{};
  unsigned v[6];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%2x:%2x:%2x:%2x:%2x:%2x%c", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &tail) != 6) {
    raise("MAC address '{}': must be six hex bytes like aa:bb:cc:dd:ee:ff", text);
  }
  for (int i = 0; i < 6; ++i) mac[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v[i]);
  return mac;
}

}  // namespace csipos::io
