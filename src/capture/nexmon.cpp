// SPDX-License-Identifier: MIT
#include "csipos/capture/nexmon.h"

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <immintrin.h>

#include <bit>
#include <cctype>
#include <cstring>
#include <cmath>
#include <cstring>

// The AVX2 path is compiled for that target only and chosen at run time.
#pragma GCC diagnostic ignored "-Wpsabi"

static_assert(std::endian::native == std::endian::little, "the CSI word decoding assumes a little-endian host");

namespace csipos::capture {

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

// Packed float: sign/magnitude for I and Q sharing one two's-complement exponent. The bit
// positions are template parameters so the per-word loop compiles to shifts and masks; 2^e is
// built from its bit pattern (e is within float's normal range for both formats) rather than
// with ldexp, a libm call per value.
template <int sign_i, int mag_i, int sign_q, int mag_q, int mag_bits, int exp_bits>
cf32 packed_float(std::uint32_t w) {
  constexpr std::uint32_t mag_mask = (1u << mag_bits) - 1u, exp_mask = (1u << exp_bits) - 1u;
  // Sign-extend the exponent field, then 2^e as a float bit pattern.
  const int e = static_cast<int>((w & exp_mask) << (32 - exp_bits)) >> (32 - exp_bits);
  const float scale = std::bit_cast<float>(static_cast<std::uint32_t>(127 + e) << 23);
  // Branch-free signs (they are random bits: a branch would mispredict half the time).
  const float i = std::bit_cast<float>(std::bit_cast<std::uint32_t>(static_cast<float>((w >> mag_i) & mag_mask) * scale) ^
                                       (((w >> sign_i) & 1u) << 31));
  const float q = std::bit_cast<float>(std::bit_cast<std::uint32_t>(static_cast<float>((w >> mag_q) & mag_mask) * scale) ^
                                       (((w >> sign_q) & 1u) << 31));
  return {i, q};
}

// Eight packed-float words at a time: the same arithmetic as packed_float on AVX2 lanes, then
// I and Q interleaved into complex pairs. Selected at run time; the scalar loop is the
// reference (tests compare both on every fixture).
template <int sign_i, int mag_i, int sign_q, int mag_q, int mag_bits, int exp_bits>
__attribute__((target("avx2"))) std::size_t packed_float_avx2(const std::uint8_t* p, std::size_t n, cf32* out) {
  const __m256i mag_mask = _mm256_set1_epi32((1 << mag_bits) - 1), one = _mm256_set1_epi32(1);
  const __m256i bias = _mm256_set1_epi32(127);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m256i w = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 4 * k));
    const __m256i e = _mm256_srai_epi32(_mm256_slli_epi32(w, 32 - exp_bits), 32 - exp_bits);
    const __m256 scale = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(e, bias), 23));
    const __m256 mi = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(w, mag_i), mag_mask)), scale);
    const __m256 mq = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(w, mag_q), mag_mask)), scale);
    const __m256 si = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(w, sign_i), one), 31));
    const __m256 sq = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(w, sign_q), one), 31));
    const __m256 i = _mm256_xor_ps(mi, si), q = _mm256_xor_ps(mq, sq);
    // (i0 q0 i1 q1 | i4 q4 i5 q5) and (i2 q2 i3 q3 | i6 q6 i7 q7) -> lanes in order.
    const __m256 lo = _mm256_unpacklo_ps(i, q), hi = _mm256_unpackhi_ps(i, q);
    _mm256_storeu_ps(reinterpret_cast<float*>(out + k), _mm256_permute2f128_ps(lo, hi, 0x20));
    _mm256_storeu_ps(reinterpret_cast<float*>(out + k + 4), _mm256_permute2f128_ps(lo, hi, 0x31));
  }
  return k;
}

bool has_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}

template <typename Decode>
void decode_words(const std::uint8_t* p, std::size_t n, cf32* out, Decode decode) {
  for (std::size_t k = 0; k < n; ++k, p += 4) {
    std::uint32_t w;
    std::memcpy(&w, p, 4);  // little-endian host (x86, ARM): the capture's byte order
    out[k] = decode(w);
  }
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

cf32 decode_nexmon_float_4366c0(std::uint32_t word) { return packed_float<29, 18, 17, 6, 11, 6>(word); }
cf32 decode_nexmon_float_4358(std::uint32_t word) { return packed_float<22, 14, 13, 5, 8, 5>(word); }

std::optional<nexmon_chip> chip_named_by(std::uint16_t chip_id) {
  if (chip_id == 0x0065) return nexmon_chip::bcm43455c0;
  if (chip_id == 0x006a) return nexmon_chip::bcm4366c0;
  return std::nullopt;
}

std::uint16_t chip_id_of(nexmon_chip chip) {
  if (chip == nexmon_chip::bcm43455c0) return 0x0065;
  if (chip == nexmon_chip::bcm4366c0) return 0x006a;
  return 0xdead;
}

nexmon_header_result decode_nexmon_header(std::span<const std::uint8_t> payload, const nexmon_options& o) {
  nexmon_header_result r;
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
  // A frame that names its chip is decoded by that chip's number format or not at all: read as
  // another's (--chip), its words give noise of the right shape and every row would be kept.
  if (const auto named = chip_named_by(h.chip_id); named && *named != o.chip) {
    r.skip_reason = *named == nexmon_chip::bcm43455c0 ? "of chip 43455c0 by its header, not --chip's" : "of chip 4366c0 by its header, not --chip's";
    return r;
  }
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
  r.csi_words = payload.subspan(at, nfft * 4);
  r.header = h;
  return r;
}

void decode_nexmon_words(std::span<const std::uint8_t> csi_words, const nexmon_options& o, std::span<cf32> out) {
  const std::size_t nfft = csi_words.size() / 4;
  if (out.size() != nfft) raise("decode_nexmon_words: {} words into {} values", nfft, out.size());
  const std::uint8_t* w = csi_words.data();
  switch (o.chip) {
    case nexmon_chip::bcm4339:
    case nexmon_chip::bcm43455c0:
      decode_words(w, nfft, out.data(), [q_first = o.q_before_i](std::uint32_t v) {
        const auto a = static_cast<float>(static_cast<std::int16_t>(v & 0xffff));
        const auto b = static_cast<float>(static_cast<std::int16_t>(v >> 16));
        return q_first ? cf32(b, a) : cf32(a, b);
      });
      break;
    case nexmon_chip::bcm4358: {
      const std::size_t done = has_avx2() ? packed_float_avx2<22, 14, 13, 5, 8, 5>(w, nfft, out.data()) : 0;
      decode_words(w + 4 * done, nfft - done, out.data() + done, decode_nexmon_float_4358);
      break;
    }
    case nexmon_chip::bcm4366c0: {
      const std::size_t done = has_avx2() ? packed_float_avx2<29, 18, 17, 6, 11, 6>(w, nfft, out.data()) : 0;
      decode_words(w + 4 * done, nfft - done, out.data() + done, decode_nexmon_float_4366c0);
      break;
    }
  }
}

nexmon_decode_result decode_nexmon_payload(std::span<const std::uint8_t> payload, const nexmon_options& o) {
  nexmon_decode_result r;
  const auto h = decode_nexmon_header(payload, o);
  if (!h.header) {
    r.skip_reason = h.skip_reason;
    return r;
  }
  nexmon_frame f;
  f.header = *h.header;
  f.csi.resize(h.csi_words.size() / 4);
  decode_nexmon_words(h.csi_words, o, f.csi);
  r.frame = std::move(f);
  return r;
}

std::string mac_to_string(const std::array<std::uint8_t, 6>& mac) {
  return fmt::format("{:02x}:{:02x}:{:02x}:{:02x}:{:02x}:{:02x}", mac[0], mac[1], mac[2], mac[3], mac[4], mac[5]);
}

std::array<std::uint8_t, 6> mac_from_string(const std::string& text) {
  // Exactly aa:bb:cc:dd:ee:ff: sscanf's %2x would take one digit ("...:0" as 00), a sign or spaces.
  const auto hex = [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; };
  bool ok = text.size() == 17;
  for (std::size_t i = 0; ok && i < 17; ++i) ok = i % 3 == 2 ? text[i] == ':' : hex(text[i]);
  if (!ok) raise("MAC address '{}': must be six hex bytes like aa:bb:cc:dd:ee:ff", text);
  std::array<std::uint8_t, 6> mac{};
  for (std::size_t i = 0; i < 6; ++i) mac[i] = static_cast<std::uint8_t>(std::stoul(text.substr(3 * i, 2), nullptr, 16));
  return mac;
}

}  // namespace csipos::capture
