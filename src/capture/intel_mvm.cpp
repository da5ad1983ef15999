// SPDX-License-Identifier: MIT
#include "csipos/capture/intel_mvm.h"

#include <algorithm>

namespace csipos::capture {

std::string to_string(mvm_format f) {
  switch (f) {
    case mvm_format::cck: return "CCK";
    case mvm_format::legacy_ofdm: return "legacy OFDM";
    case mvm_format::ht: return "HT";
    case mvm_format::vht: return "VHT";
    case mvm_format::he: return "HE";
    case mvm_format::eht: return "EHT";
  }
  return "unknown format " + std::to_string(static_cast<int>(f));
}

namespace {

// The tones lo..hi and -hi..-lo, ascending.
void add_band(std::vector<int>& tones, int lo, int hi) {
  for (int s = -hi; s <= -lo; ++s) tones.push_back(s);
  for (int s = lo; s <= hi; ++s) tones.push_back(s);
}

std::vector<int> symmetric(std::initializer_list<int> positive) {
  std::vector<int> out;
  for (const int p : positive) out.push_back(-p), out.push_back(p);
  return out;
}

// The reported tones of the 160 MHz plans with `gap` padding entries after the lower half.
std::vector<int> padded(const std::vector<int>& tones, std::size_t gap) {
  std::vector<int> out(tones.begin(), tones.begin() + static_cast<std::ptrdiff_t>(tones.size() / 2));
  out.insert(out.end(), gap, padding_entry);
  out.insert(out.end(), tones.begin() + static_cast<std::ptrdiff_t>(tones.size() / 2), tones.end());
  return out;
}

}  // namespace

std::optional<mvm_tone_plan> mvm_tones(mvm_format format, int width_mhz, int num_reported, double carrier_hz) {
  mvm_tone_plan p;
  const double bw = width_mhz * 1e6;
  if (format == mvm_format::legacy_ofdm && width_mhz == 20) {
    p.numerology = vht_numerology(bw, carrier_hz);
    add_band(p.reported, 1, 26);
    p.pilots = symmetric({7, 21});
  } else if ((format == mvm_format::ht || format == mvm_format::vht) && (width_mhz == 20 || width_mhz == 40)) {
    p.numerology = vht_numerology(bw, carrier_hz);
    if (width_mhz == 20) {
      add_band(p.reported, 1, 28);
      p.pilots = symmetric({7, 21});
    } else {
      add_band(p.reported, 2, 58);
      p.pilots = symmetric({11, 25, 53});
    }
  } else if (format == mvm_format::vht && (width_mhz == 80 || width_mhz == 160)) {
    p.numerology = vht_numerology(bw, carrier_hz);
    for (const int i : p.numerology.used_subcarriers) p.reported.push_back(subcarrier_number(i, p.numerology.num_subcarriers));
    p.pilots = width_mhz == 80 ? symmetric({11, 39, 75, 103}) : symmetric({25, 53, 89, 117, 139, 167, 203, 231});
    if (width_mhz == 160 && num_reported == 498) p.reported = padded(p.reported, 14);
  } else if (format == mvm_format::he && width_mhz <= 160) {
    p.numerology = he_numerology(bw, carrier_hz);
    for (const int i : p.numerology.used_subcarriers) p.reported.push_back(subcarrier_number(i, p.numerology.num_subcarriers));
    switch (width_mhz) {
      case 20: p.pilots = symmetric({22, 48, 90, 116}); break;
      case 40: p.pilots = symmetric({10, 36, 78, 104, 144, 170, 212, 238}); break;
      case 80: p.pilots = symmetric({24, 92, 158, 226, 266, 334, 400, 468}); break;
      default:  // each HE80 segment's pilots around its own centre at +-512
        for (const int q : {24, 92, 158, 226, 266, 334, 400, 468}) {
          for (const int c : {-512, 512}) p.pilots.push_back(c - q), p.pilots.push_back(c + q);
        }
        if (num_reported == 2020) p.reported = padded(p.reported, 28);
    }
  } else {
    return std::nullopt;
  }
  if (static_cast<int>(p.reported.size()) != num_reported) return std::nullopt;
  std::sort(p.pilots.begin(), p.pilots.end());
  auto& used = p.numerology.used_subcarriers;
  used.clear();
  for (const int s : p.reported) {
    if (s != padding_entry && !std::binary_search(p.pilots.begin(), p.pilots.end(), s)) {
      used.push_back(subcarrier_index(s, p.numerology.num_subcarriers));
    }
  }
  p.numerology.cp_length = std::min(p.numerology.cp_length, static_cast<int>(used.size()));
  return p;
}

}  // namespace csipos::capture
