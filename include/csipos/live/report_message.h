// SPDX-License-Identifier: MIT
// The per-packet report an AP agent publishes (topic csipos/v1/<site>/reports/<ap>/<device>) and
// the fusion service reads: what one AP concluded about one packet of one device - per TX
// antenna the mean and covariance of its probability map, optionally the map itself.
//
// Wire format, version 2 (little-endian, no padding; docs/deploy.md):
//   "CSR" 0x02            magic and version
//   u8  dims              2 or 3 (the grid's dimensions)
//   u8  num_tx            1..8
//   u16 flags             bit 0: maps follow; bit 1: every covariance is its network's
//                         calibrated one (model/model.h calibration); other bits must be 0
//   f64 time_s            the packet's capture time [s since the epoch]
//   u32 sequence          the packet's 802.11 sequence number (0..4095)
//   u64 model_id          which trained models produced it (their checkpoints' hash)
//   u64 grid_id           the networks' grid (grid/grid_fingerprint.h; 0: they have no one grid)
//   u8 len + bytes        site, AP and device names (1..64 bytes each, printable ASCII)
//   num_tx x { u8 tx (0..7, or 255: a network of every TX antenna); f64 mean[dims]; f64 covariance upper triangle, row-major [dims (dims+1) / 2] }
//                         (positive semi-definite to rounding: a map on one point has covariance 0)
//   if maps: u32 K (1..65536), then num_tx x f32 map[K] (probabilities: >= 0, sum 1 within 1e-3)
// Version 1 is version 2 without grid_id: it decodes with grid_id 0, so a service upgraded before
// its agents still reads them (and refuses their maps where it fuses maps: their grid is unknown).
// Bit 1 came later within version 2: a service from before it rejects such reports ("unknown
// flags"), so a site upgrades its service before its agents.
// Anything else - short, long, another version, a non-finite or indefinite moment, a mean beyond
// 1e7 m (core/units.h max_position_m) or a variance beyond its square, a
// topic that names another site, AP or device - is rejected with a reason the service counts.
#pragma once

#include "csipos/core/names.h"
#include "csipos/core/receiver_id.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace csipos::live {

/// The version encode_report writes; decode_report reads it and version 1.
inline constexpr std::uint8_t report_version = 2;
/// The largest payload accepted (a report with 8 TX maps of 65,536 cells is about 2 MB).
inline constexpr std::size_t max_report_bytes = 4u << 20;

/// One network's estimate: the report's AP and `tx` are its receiver (core/receiver_id.h).
struct tx_estimate {
  /// Its TX antenna, or nullopt for a network of every TX antenna.
  std::optional<int> tx = 0;
  /// [dims] metres.
  std::vector<double> mean;
  /// [dims x dims] symmetric positive semi-definite, m^2.
  std::vector<double> covariance;
  /// [K] or empty.
  std::vector<float> map;
};

struct device_report {
  std::string site, ap, device;
  double time_s = 0.0;
  std::uint32_t sequence = 0;
  std::uint64_t model_id = 0;
  /// grid/grid_fingerprint.h of the networks' grid; 0 when they have no one grid (or a version 1
  /// report, which has no field for it).
  std::uint64_t grid_id = 0;
  int dims = 2;
  /// Every estimate's covariance is its network's calibrated one (flags bit 1); false: as the
  /// maps state it (a network without a calibration, or an agent asked for the raw one).
  bool calibrated = false;
  std::vector<tx_estimate> tx;

  /// The receiver of its `i`-th estimate.
  receiver_id receiver(std::size_t i) const { return {.ap = ap, .tx = tx[i].tx}; }
};

/// Throws csipos::error when the report itself is not valid (the same rules as decoding), so a
/// bad report is never sent.
std::vector<std::uint8_t> encode_report(const device_report& report);

struct report_decode_result {
  std::optional<device_report> report;
  /// Why it was rejected: a short static reason (counted per reason), empty when accepted.
  std::string_view reject_reason;
};

/// Decodes and validates one payload. Never throws on bad bytes; allocates no more than the
/// payload's size implies.
report_decode_result decode_report(std::span<const std::uint8_t> payload);

/// The topic of a report, and its parts back: nullopt unless it is exactly
/// csipos/v1/<site>/reports/<ap>/<device> with valid names.
std::string report_topic(std::string_view site, std::string_view ap, std::string_view device);
struct report_topic_parts {
  std::string site, ap, device;
};
std::optional<report_topic_parts> parse_report_topic(std::string_view topic);

/// decode_report plus the topic check: the payload's site, AP and device must be the topic's.
report_decode_result decode_report_on_topic(std::string_view topic, std::span<const std::uint8_t> payload);

/// Which of `parts` fusion-service instances fuses `device` (--partition): FNV-1a of the name,
/// mod parts - the same on every machine, so instances agree without talking.
std::uint32_t device_partition(std::string_view device, std::uint32_t parts);

/// Names (site, AP, device): core/names.h.
using csipos::valid_name;

}  // namespace csipos::live
