// SPDX-License-Identifier: MIT
// Frames decoded by a reader -> one capture. A reader that reports each frame's tones by a tone
// plan (FeitCSI, PicoScenes) hands over the frames with the plan each one has; assembly counts
// the frames per shape, keeps one (select_shape: the most frames, or the --select-ed), and lays
// the kept frames' tones onto the grid. Every frame not kept is counted under its reason.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/capture/csi_capture.h"

#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace csipos::capture {

/// One grid frames are reported on: the numerology (its trained tones), where each reported
/// entry goes on it, and the antennas.
struct frame_grid {
  ofdm_numerology numerology;
  /// [reported entry] centred subcarrier index, or -1 (a pilot, padding: left untrained).
  std::vector<int> destination;
  int num_rx = 1, num_tx = 1;
};

/// The grid a frame's tones go on, or why it has none ("HE-MU 20 MHz with 242 tones (not a tone
/// plan csipos knows)"): what each reader's tone plan lookup gives.
struct planned_grid {
  std::optional<frame_grid> grid;
  std::string reason;
};

/// A reader's grids, one per key (format, width, tones, antennas, ...), each made once: a frame
/// then costs a map lookup, not a tone plan. grids() is what assemble_capture takes.
template <typename Key>
class grid_cache {
 public:
  struct entry {
    int index = -1;      // into grids(); -1: no grid, for `reason`
    std::string reason;  // stays put while the cache lives (decoded_frame views it)
  };
  /// Key's entry, made by `make()` (a planned_grid) the first time the key is seen.
  template <typename Make>
  const entry& of(const Key& key, Make&& make) {
    auto [it, fresh] = entries_.try_emplace(key);
    if (fresh) {
      auto g = make();
      if (g.grid) {
        it->second.index = static_cast<int>(grids_.size());
        grids_.push_back(std::move(*g.grid));
      } else {
        it->second.reason = std::move(g.reason);
      }
    }
    return it->second;
  }
  const std::vector<frame_grid>& grids() const { return grids_; }

 private:
  std::vector<frame_grid> grids_;
  std::map<Key, entry> entries_;
};

/// The shape (csi_capture.h) of a grid's frames.
capture_shape shape_of(const frame_grid& grid);
/// Writes a frame's reported entries ([RX, TX, entry]) onto `row` ([W, MR, MT], zeroed by the
/// caller: untrained tones stay 0).
void place_on_grid(const frame_grid& grid, std::span<const cf32> reported, cf32* row);

struct decoded_frame {
  /// Index into the grids; -1: not kept, for `drop_reason`.
  int grid = -1;
  /// A frame dropped before the shape is chosen (another station's, an unknown tone plan); a
  /// frame so dropped does not count towards the choice of shape. A view: the reader keeps each
  /// reason once (a literal, or its per-grid text) instead of a copy per frame.
  std::string_view drop_reason;
  double time_s = 0.0;
  /// [RX, TX, reported entry], as stored by the firmware.
  std::span<const cf32> csi;
};

/// The capture of the frames of the kept shape, in frame order. Grids of one shape (HT20 and
/// VHT20 both report 56 tones) count together; of the kept shape, the frames on the carrier of
/// most frames are kept and the others counted as "another carrier: ... MHz". `report` holds the
/// reader's own counts and gains the drops.
csi_capture assemble_capture(const std::vector<frame_grid>& grids, std::span<const decoded_frame> frames,
                             const shape_selection& selection, import_report report);

}  // namespace csipos::capture
