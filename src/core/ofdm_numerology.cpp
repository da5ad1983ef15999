// SPDX-License-Identifier: MIT
#include "csipos/core/ofdm_numerology.h"

#include "csipos/core/error.h"

#include <cmath>
#include <cstdlib>

namespace csipos {
namespace {

// Appends the centred indices of subcarrier numbers lo..hi and -hi..-lo.
void add_symmetric_band(std::vector<int>& used, int lo, int hi, int num_subcarriers) {
  for (int s = -hi; s <= -lo; ++s) used.push_back(subcarrier_index(s, num_subcarriers));
  for (int s = lo; s <= hi; ++s) used.push_back(subcarrier_index(s, num_subcarriers));
}

// The bandwidth in whole MHz, one of 20, 40, 80 and 160; else csipos::error.
long channel_mhz(double bandwidth_hz) {
  const long mhz = std::lround(bandwidth_hz / 1e6);
  if (!(std::abs(bandwidth_hz - static_cast<double>(mhz) * 1e6) <= 1.0) || (mhz != 20 && mhz != 40 && mhz != 80 && mhz != 160)) {
    raise("unsupported bandwidth {} Hz; must be 20, 40, 80 or 160 MHz", bandwidth_hz);
  }
  return mhz;
}

}  // namespace

ofdm_numerology vht_numerology(double bandwidth_hz, double carrier_hz) {
  ofdm_numerology n{.carrier_hz = carrier_hz, .bandwidth_hz = bandwidth_hz, .num_subcarriers = 0, .subcarrier_spacing_hz = 312.5e3,
                    .cp_length = 0, .used_subcarriers = {}};
  switch (channel_mhz(bandwidth_hz)) {
    case 20:
      n.num_subcarriers = 64;
      add_symmetric_band(n.used_subcarriers, 1, 28, 64);
      break;
    case 40:
      n.num_subcarriers = 128;
      add_symmetric_band(n.used_subcarriers, 2, 58, 128);
      break;
    case 80:
      n.num_subcarriers = 256;
      add_symmetric_band(n.used_subcarriers, 2, 122, 256);
      break;
    case 160:
      n.num_subcarriers = 512;
      // Two VHT80 segments around their own DC at +-128: tones +-6..126 and +-130..250.
      for (int s = -250; s <= -130; ++s) n.used_subcarriers.push_back(subcarrier_index(s, 512));
      for (int s = -126; s <= -6; ++s) n.used_subcarriers.push_back(subcarrier_index(s, 512));
      for (int s = 6; s <= 126; ++s) n.used_subcarriers.push_back(subcarrier_index(s, 512));
      for (int s = 130; s <= 250; ++s) n.used_subcarriers.push_back(subcarrier_index(s, 512));
      break;
  }
  n.cp_length = n.num_subcarriers / 4;
  return n;
}

ofdm_numerology he_numerology(double bandwidth_hz, double carrier_hz) {
  ofdm_numerology n{.carrier_hz = carrier_hz, .bandwidth_hz = bandwidth_hz, .num_subcarriers = 0, .subcarrier_spacing_hz = 78.125e3,
                    .cp_length = 0, .used_subcarriers = {}};
  const long mhz = channel_mhz(bandwidth_hz);
  n.num_subcarriers = static_cast<int>(256 * (mhz / 20));
  const int w = n.num_subcarriers;
  switch (mhz) {
    case 20: add_symmetric_band(n.used_subcarriers, 2, 122, w); break;
    case 40: add_symmetric_band(n.used_subcarriers, 3, 244, w); break;
    case 80: add_symmetric_band(n.used_subcarriers, 3, 500, w); break;
    default:  // two HE80 segments around their own DC at +-512
      for (int s = -1012; s <= -515; ++s) n.used_subcarriers.push_back(subcarrier_index(s, w));
      for (int s = -509; s <= -12; ++s) n.used_subcarriers.push_back(subcarrier_index(s, w));
      for (int s = 12; s <= 509; ++s) n.used_subcarriers.push_back(subcarrier_index(s, w));
      for (int s = 515; s <= 1012; ++s) n.used_subcarriers.push_back(subcarrier_index(s, w));
  }
  n.cp_length = w / 16;
  return n;
}

ofdm_numerology numerology_at_spacing(double bandwidth_hz, double subcarrier_spacing_hz, double carrier_hz) {
  if (subcarrier_spacing_hz == 312.5e3) return vht_numerology(bandwidth_hz, carrier_hz);
  if (subcarrier_spacing_hz == 78.125e3) return he_numerology(bandwidth_hz, carrier_hz);
  raise("subcarrier spacing {} Hz; must be 312500 (VHT) or 78125 (HE)", subcarrier_spacing_hz);
}

double subcarrier_frequency_hz(const ofdm_numerology& numerology, int array_index) {
  return numerology.carrier_hz +
         subcarrier_number(array_index, numerology.num_subcarriers) *
             numerology.subcarrier_spacing_hz;
}

void validate(const ofdm_numerology& n) {
  if (!(n.carrier_hz > 0.0) || !std::isfinite(n.carrier_hz)) {
    raise("ofdm_numerology::carrier_hz = {}; must be finite and > 0", n.carrier_hz);
  }
  if (!(n.bandwidth_hz > 0.0) || !std::isfinite(n.bandwidth_hz)) {
    raise("ofdm_numerology::bandwidth_hz = {}; must be finite and > 0", n.bandwidth_hz);
  }
  if (n.num_subcarriers < 2 || n.num_subcarriers % 2 != 0 || n.num_subcarriers > 4096) {
    raise("ofdm_numerology::num_subcarriers = {}; must be even and in [2, 4096]",
          n.num_subcarriers);
  }
  if (!(n.subcarrier_spacing_hz > 0.0) || !std::isfinite(n.subcarrier_spacing_hz)) {
    raise("ofdm_numerology::subcarrier_spacing_hz = {}; must be finite and > 0",
          n.subcarrier_spacing_hz);
  }
  // W tones that far apart span the bandwidth: a header saying otherwise describes another grid.
  if (std::abs(n.num_subcarriers * n.subcarrier_spacing_hz - n.bandwidth_hz) > 1e-6 * n.bandwidth_hz) {
    raise("ofdm_numerology::bandwidth_hz = {:g}; W = {} tones {:g} kHz apart span {:g} MHz", n.bandwidth_hz, n.num_subcarriers,
          n.subcarrier_spacing_hz / 1e3, n.num_subcarriers * n.subcarrier_spacing_hz / 1e6);
  }
  if (n.used_subcarriers.empty()) {
    raise("ofdm_numerology::used_subcarriers is empty; at least one tone must be trained");
  }
  int previous = -1;
  for (int i : n.used_subcarriers) {
    if (i < 0 || i >= n.num_subcarriers) {
      raise("ofdm_numerology::used_subcarriers contains {}; must be in [0, {})", i,
            n.num_subcarriers);
    }
    if (i <= previous) {
      raise("ofdm_numerology::used_subcarriers is not strictly ascending at {}", i);
    }
    previous = i;
  }
  if (n.cp_length < 1 || n.cp_length > static_cast<int>(n.used_subcarriers.size())) {
    raise("ofdm_numerology::cp_length = {}; must be in [1, {}] (number of used subcarriers)",
          n.cp_length, n.used_subcarriers.size());
  }
}

}  // namespace csipos
