// SPDX-License-Identifier: MIT
// csipos export-nexmon --in ds.h5 --out-dir DIR [--chip 4366c0] [--mac 02:00:00:00:00:01]
//                      [--interval 0.01] [--channel N]
// A dataset as the APs' Nexmon firmware would have sent it: per AP b one capture
// DIR/<AP name>.pcap of the UDP frames (one per RX core and spatial stream of every row the AP
// heard; sequence number = row mod 4096; the row's time, or row x --interval), and DIR/rows.h5,
// the dataset as those frames carry it - the chip's number format applied, what an agent that
// reads the frames computes on. Replayed with `csipos agent --replay`, or sent as UDP, it drives
// the live system with simulated rooms; the offline result on rows.h5 is what it must equal.
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "csipos/capture/nexmon_encode.h"
#include "csipos/capture/nexmon_grouper.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/io/staged_directory.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace csipos::app {
namespace {

struct export_options {
  std::string in, out_dir, chip = "4366c0", mac = "02:00:00:00:00:01";
  double interval_s = 0.01;
  int channel = 0;
};

// The centre channel number of a carrier: 5 GHz channels every 5 MHz from 5000 MHz, 2.4 GHz
// from 2407 MHz (the inverse of wifi_channel_frequency_hz).
int channel_of(double carrier_hz) {
  const double mhz = carrier_hz / 1e6;
  const double c = mhz >= 4900.0 ? (mhz - 5000.0) / 5.0 : (mhz - 2407.0) / 5.0;
  const long n = std::lround(c);
  if (std::abs(c - static_cast<double>(n)) > 1e-6 || n < 1 || n > 200) {
    raise("export-nexmon: carrier {} MHz is not a Wi-Fi channel's centre; give --channel", mhz);
  }
  return static_cast<int>(n);
}

void run(const export_options& o) {
  if (o.channel < 0 || o.channel > 200) usage("--channel {}; must be 1..200 (0: the dataset's carrier)", o.channel);
  const io::dataset_reader reader(o.in);
  const auto& h = reader.header();
  const capture::nexmon_options decode{.chip = capture::nexmon_chip_from_string(o.chip)};
  capture::nexmon_header frame;
  frame.source_mac = capture::mac_from_string(o.mac);
  frame.chanspec = capture::nexmon_chanspec(o.channel > 0 ? o.channel : channel_of(h.numerology.carrier_hz), h.numerology.bandwidth_hz);
  frame.chip_id = capture::chip_id_of(decode.chip);  // as the chip's firmware names itself
  std::set<std::string> names;
  for (const auto& ap : h.aps) {
    // The AP's name becomes a file name: one of each, and nothing that leaves the folder.
    if (ap.name.empty() || ap.name == "." || ap.name == ".." || ap.name.find_first_of("/\\") != std::string::npos ||
        !names.insert(ap.name).second) {
      raise("export-nexmon: '{}': AP name '{}' cannot name its capture file (empty, a path or a duplicate)", o.in, ap.name);
    }
    if (ap.num_rx * ap.num_tx > 32) raise("export-nexmon: AP '{}' has {} x {} antennas; Nexmon frames carry at most 32 pairs", ap.name, ap.num_rx, ap.num_tx);
  }
  const std::filesystem::path inputs[] = {o.in};
  io::staged_directory out(o.out_dir, "export-nexmon", inputs);

  const std::size_t n = reader.num_samples(), num_aps = h.aps.size();
  std::vector<capture::pcap_writer> pcaps(num_aps);
  std::vector<capture::nexmon_grouper> groupers;
  for (const auto& ap : h.aps) groupers.emplace_back(h.numerology, ap.num_rx, ap.num_tx, decode);
  io::dataset_header rows_header = h;
  rows_header.created_by = "csipos 0.1.0 export-nexmon";
  rows_header.has_time = true;  // the frames' times
  io::dataset_writer rows((out.staging() / "rows.h5").string(), rows_header);
  std::size_t frames = 0;
  double max_error = 0.0, max_value = 0.0;
  const bool int16_chip = decode.chip == capture::nexmon_chip::bcm4339 || decode.chip == capture::nexmon_chip::bcm43455c0;
  constexpr std::size_t block = 256;
  for (std::size_t first = 0; first < n; first += block) {
    auto chunk = reader.read(first, std::min(block, n - first));
    if (chunk.time_s.empty()) {
      chunk.time_s.resize(chunk.num_samples);
      for (std::size_t i = 0; i < chunk.num_samples; ++i) chunk.time_s[i] = static_cast<double>(first + i) * o.interval_s;
    }
    for (std::size_t i = 0; i < chunk.num_samples; ++i) {
      frame.sequence = static_cast<std::uint16_t>((first + i) % 4096);
      for (std::size_t b = 0; b < num_aps; ++b) {
        const auto per_row = chunk.csi[b].size() / chunk.num_samples;
        const std::span<cf32> row(chunk.csi[b].data() + i * per_row, per_row);
        if (!chunk.valid.empty() && !chunk.valid[b][i]) continue;  // the AP did not hear it: no frames
        if (int16_chip) {
          // The chip's CSI is 16-bit integers: the row, scaled by a power of two (exact) so that its
          // largest component is near 2^14, keeps its shape. Unscaled, simulated CSI (|h| ~ 1e-2)
          // would round to zeros. A row's gain does not move its position (features are normalised).
          float largest = 0.0f;
          for (const cf32 v : row) largest = std::max({largest, std::abs(v.real()), std::abs(v.imag())});
          if (largest > 0.0f) {
            const float gain = std::exp2(std::floor(std::log2(16384.0f / largest)));
            for (auto& v : row) v *= gain;
          }
        }
        std::optional<capture::nexmon_row> back;
        for (const auto& payload : capture::encode_nexmon_row(row, h.aps[b].num_rx, h.aps[b].num_tx, frame, decode)) {
          pcaps[b].add(chunk.time_s[i], capture::nexmon_udp_frame(payload));
          back = groupers[b].add(payload, chunk.time_s[i]);
          ++frames;
        }
        if (!back) raise("export-nexmon: row {} of AP '{}' did not decode back from its frames", first + i, h.aps[b].name);
        for (std::size_t k = 0; k < per_row; ++k) {
          max_error = std::max(max_error, static_cast<double>(std::abs(back->csi[k] - row[k])));
          max_value = std::max(max_value, static_cast<double>(std::abs(row[k])));
        }
        std::copy(back->csi.begin(), back->csi.end(), row.begin());
      }
    }
    rows.append(chunk);
  }
  for (std::size_t b = 0; b < num_aps; ++b) pcaps[b].write(out.staging() / (h.aps[b].name + ".pcap"));
  rows.commit();
  out.commit();
  fmt::print("wrote '{}': {} rows as {} Nexmon {} frames ({} AP capture{}, rows.h5); the chip's format moved CSI by at most "
             "{:.2e} (largest |CSI| {:.2e}){}\n",
             o.out_dir, n, frames, to_string(decode.chip), num_aps, num_aps == 1 ? "" : "s", max_error, max_value,
             int16_chip ? "; its 16-bit integers: each row scaled by a power of two first (rows.h5 holds the scaled CSI)" : "");
}

}  // namespace

void add_export_nexmon_command(CLI::App& app) {
  auto o = std::make_shared<export_options>();
  auto* cmd = add_sibling_subcommand(app, "export-nexmon");
  cmd->add_option("--in", o->in, "dataset to export")->required();
  cmd->add_option("--out-dir", o->out_dir, "folder for <AP name>.pcap per AP and rows.h5 (replaced as a whole)")->required();
  cmd->add_option("--chip", o->chip, "the number format: 4339, 43455c0, 4358 or 4366c0")->capture_default_str();
  cmd->add_option("--mac", o->mac, "the transmitter's MAC address in every frame")->capture_default_str();
  cmd->add_option("--interval", o->interval_s, "seconds between rows when the dataset has no times")
      ->capture_default_str()
      ->check(range_check({.min = 0.0, .max = 3600.0, .min_open = true}));
  cmd->add_option("--channel", o->channel, "channel number in the frames' chanspec (default: the dataset's carrier)");
  cmd->callback([o] { run(*o); });
}

}  // namespace csipos::app
