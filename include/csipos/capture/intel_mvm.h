// SPDX-License-Identifier: MIT
// The CSI of Intel's MVM firmware (AX200, AX210), as both FeitCSI and PicoScenes record it:
// int16 (real, imaginary) pairs ordered [RX, TX, reported tone], the reported tones in ascending
// subcarrier order, the pilot tones reported as zero. Which tones a frame reports depends on its
// format and width: mvm_tones gives the plan (the tables of FeitCSI's include/Csi.h and of
// PicoScenes' CSISegment, which agree).
#pragma once

#include "csipos/core/ofdm_numerology.h"

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace csipos::capture {

/// A frame's format, as the firmware's rate flags number them (FeitCSI's header, bits 8-10).
enum class mvm_format { cck = 0, legacy_ofdm = 1, ht = 2, vht = 3, he = 4, eht = 5 };
std::string to_string(mvm_format format);

/// A reported entry that is no tone: some firmware (PicoScenes' AX200 firmware 67 and 68) pads
/// the 160 MHz plans between their two 80 MHz halves.
inline constexpr int padding_entry = std::numeric_limits<int>::min();

/// The reported tones of a (format, width) in the order the CSI lists them, as subcarrier numbers
/// (or padding_entry), and which of them are pilots; on the grid the format defines (legacy 52
/// and HT/VHT on 312.5 kHz, HE on 78.125 kHz: core/ofdm_numerology.h).
struct mvm_tone_plan {
  ofdm_numerology numerology;  // used_subcarriers: the reported tones less the pilots
  std::vector<int> reported;   // subcarrier numbers, ascending, or padding_entry
  std::vector<int> pilots;     // subcarrier numbers, sorted
};

/// The plan of `num_reported` entries; nullopt for a combination the firmware does not report
/// or whose count differs. VHT160 with 498 and HE160 with 2020 entries are the padded plans
/// (14 and 28 entries between the halves, as csiread reads PicoScenes' files).
std::optional<mvm_tone_plan> mvm_tones(mvm_format format, int width_mhz, int num_reported, double carrier_hz);

}  // namespace csipos::capture
