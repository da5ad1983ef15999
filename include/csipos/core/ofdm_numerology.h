// SPDX-License-Identifier: MIT
// OFDM numerology of IEEE 802.11 VHT/HT channels: FFT size, subcarrier spacing, cyclic prefix and
// the trained tones, in the centred subcarrier order used throughout csipos (docs/dataset-format.md):
// array index i = s + W/2 for subcarrier number s in {-W/2 ... W/2-1}; DC at i = W/2.
#pragma once

#include <vector>

namespace csipos {

/// The OFDM grid a CSI capture lives on.
struct ofdm_numerology {
  /// Carrier (centre) frequency [Hz].
  double carrier_hz = 5.21e9;
  /// Channel bandwidth [Hz]: 20, 40, 80 or 160 MHz.
  double bandwidth_hz = 80e6;
  /// FFT size W = number of subcarriers, including nulls and guards.
  int num_subcarriers = 256;
  /// Subcarrier spacing [Hz].
  double subcarrier_spacing_hz = 312.5e3;
  /// Cyclic-prefix length C [samples] (W/4 for the 0.8 us long guard interval).
  int cp_length = 64;
  /// Centred array indices i of the trained tones, ascending.
  std::vector<int> used_subcarriers;

  friend bool operator==(const ofdm_numerology&, const ofdm_numerology&) = default;
};

/// Subcarrier number s of centred array index i: s = i - W/2.
constexpr int subcarrier_number(int array_index, int num_subcarriers) {
  return array_index - num_subcarriers / 2;
}
/// Centred array index i of subcarrier number s: i = s + W/2.
constexpr int subcarrier_index(int subcarrier_number, int num_subcarriers) {
  return subcarrier_number + num_subcarriers / 2;
}

/// The IEEE 802.11ac VHT numerology at `bandwidth_hz` (20, 40, 80 or 160 MHz):
/// W = 64/128/256/512, spacing 312.5 kHz, C = W/4, trained tones VHT20 +-1..28,
/// VHT40 +-2..58, VHT80 +-2..122, VHT160 +-6..126 and +-130..250.
/// Throws csipos::error for any other bandwidth.
ofdm_numerology vht_numerology(double bandwidth_hz, double carrier_hz = 5.21e9);

/// The IEEE 802.11ax HE (HE-SU) numerology at `bandwidth_hz`: 4x the tones of VHT, W =
/// 256/512/1024/2048 at 78.125 kHz spacing; C = W/16, the same 0.8 us of delay taps as VHT's C
/// at each bandwidth; trained tones HE20 +-2..122 (242), HE40 +-3..244 (484), HE80 +-3..500
/// (996), HE160 +-12..509 and +-515..1012 (1992). Throws csipos::error for another bandwidth.
ofdm_numerology he_numerology(double bandwidth_hz, double carrier_hz = 5.21e9);

/// The numerology of tones `subcarrier_spacing_hz` apart at `bandwidth_hz`: VHT's (312.5 kHz)
/// or HE's (78.125 kHz) - what a dataset, a checkpoint or a caller that records only the spacing
/// means. Throws csipos::error for another spacing or bandwidth.
ofdm_numerology numerology_at_spacing(double bandwidth_hz, double subcarrier_spacing_hz, double carrier_hz = 5.21e9);

/// Frequency [Hz] of centred array index i: carrier + (i - W/2) * spacing.
double subcarrier_frequency_hz(const ofdm_numerology& numerology, int array_index);

/// Checks a numerology read from outside; throws csipos::error naming the violated field,
/// e.g. "ofdm_numerology::cp_length = 300; must be <= number of used subcarriers (242)".
void validate(const ofdm_numerology& numerology);

}  // namespace csipos
