// SPDX-License-Identifier: MIT
// csipos inspect FILE: a human summary of a dataset file.
#include "commands.h"
#include "csipos/core/units.h"
#include "csipos/dsp/snr_estimate.h"
#include "csipos/io/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace csipos::app {
namespace {

// 4 blocks of 16 rows: 64 rows, enough for a median SNR and a mean power to 0.1 dB, and a few
// HDF5 chunks read (the estimate, not the read, is what costs: ~0.1 ms per row).
constexpr std::size_t sample_blocks = 4;
constexpr std::size_t sample_block_rows = 16;

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void run_inspect(const std::string& path) {
  const io::dataset_reader reader(path);
  const auto& h = reader.header();
  const auto& n = h.numerology;
  const std::size_t rows = reader.num_samples();
  fmt::print("{}\n", path);
  fmt::print("  created by      {}{}\n", h.created_by,
             h.scenario.empty() ? "" : fmt::format(", scenario '{}'", h.scenario));
  fmt::print("  samples         {} ({}-D positions{}{})\n", rows, h.num_dims,
             h.has_time ? ", timestamps" : "", h.has_valid ? ", per-AP valid flags" : "");
  const int s_lo = subcarrier_number(n.used_subcarriers.front(), n.num_subcarriers);
  const int s_hi = subcarrier_number(n.used_subcarriers.back(), n.num_subcarriers);
  fmt::print("  OFDM            carrier {:.4f} GHz, bandwidth {:.0f} MHz, W = {}, spacing {:.1f} kHz, "
             "CP {} samples\n",
             n.carrier_hz / 1e9, n.bandwidth_hz / 1e6, n.num_subcarriers,
             n.subcarrier_spacing_hz / 1e3, n.cp_length);
  fmt::print("  trained tones   {} of {} (subcarriers {} .. {})\n", n.used_subcarriers.size(),
             n.num_subcarriers, s_lo, s_hi);
  if (!h.area_min_m.empty()) {
    fmt::print("  target area     [{:.2f}, {:.2f}] x [{:.2f}, {:.2f}] m\n", h.area_min_m[0],
               h.area_max_m[0], h.area_min_m[1], h.area_max_m[1]);
  }

  // Bounding box, time range and who heard what from the small datasets; power and SNR from a
  // sample of the CSI: up to sample_blocks blocks of sample_block_rows rows spread over the
  // file, so inspecting a large file reads a few MB, not all of it.
  const auto positions = reader.read_positions();
  std::vector<double> lo(h.num_dims, std::numeric_limits<double>::infinity());
  std::vector<double> hi(h.num_dims, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < rows; ++i) {
    for (int d = 0; d < h.num_dims; ++d) {
      lo[d] = std::min(lo[d], positions[i * h.num_dims + d]);
      hi[d] = std::max(hi[d], positions[i * h.num_dims + d]);
    }
  }
  const auto times = reader.read_times();
  const auto [t_min_it, t_max_it] = std::minmax_element(times.begin(), times.end());
  const double t_min = times.empty() ? 0.0 : *t_min_it, t_max = times.empty() ? 0.0 : *t_max_it;
  const std::size_t num_aps = h.aps.size();
  std::vector<std::size_t> heard(num_aps, rows);
  for (std::size_t b = 0; b < num_aps && h.has_valid; ++b) {
    const auto valid = reader.read_valid(b);
    heard[b] = static_cast<std::size_t>(std::count(valid.begin(), valid.end(), std::uint8_t{1}));
  }
  std::vector<double> power(num_aps, 0.0);
  std::vector<std::size_t> sampled(num_aps, 0);
  std::vector<std::vector<double>> snr(num_aps);
  const std::size_t blocks = std::min(sample_blocks, (rows + sample_block_rows - 1) / sample_block_rows);
  io::dataset_chunk c;
  // A small file is read whole, block after block (spread blocks would overlap and count rows
  // twice); a larger one in `blocks` blocks at equal steps through it.
  const bool whole = rows <= sample_blocks * sample_block_rows;
  for (std::size_t k = 0; k < blocks; ++k) {
    const std::size_t first = whole ? k * sample_block_rows : k * (rows - sample_block_rows) / (blocks - 1);
    reader.read_into(first, sample_block_rows, c);
    for (std::size_t b = 0; b < num_aps; ++b) {
      const int pairs = h.aps[b].num_rx * h.aps[b].num_tx;
      const std::size_t row = static_cast<std::size_t>(n.num_subcarriers) * pairs;
      for (std::size_t i = 0; i < c.num_samples; ++i) {
        if (h.has_valid && c.valid[b][i] == 0) continue;
        const std::span<const cf32> csi(c.csi[b].data() + i * row, row);
        double p = 0.0;
        for (const auto& x : csi) p += std::norm(x);
        power[b] += p / static_cast<double>(n.used_subcarriers.size() * pairs);
        ++sampled[b];
        snr[b].push_back(dsp::estimate_snr(csi, n, pairs).snr_db());
      }
    }
  }
  if (rows > 0) {
    if (h.num_dims == 2) {
      fmt::print("  positions       x {:.3f} .. {:.3f} m, y {:.3f} .. {:.3f} m\n", lo[0], hi[0], lo[1], hi[1]);
    } else {
      fmt::print("  positions       x {:.3f} .. {:.3f} m, y {:.3f} .. {:.3f} m, z {:.3f} .. {:.3f} m\n",
                 lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
    }
    if (h.has_time) fmt::print("  time            {:.3f} .. {:.3f} s\n", t_min, t_max);
  }
  fmt::print("  access points   {}\n", num_aps);
  for (std::size_t b = 0; b < num_aps; ++b) {
    const auto& ap = h.aps[b];
    std::string where;
    if (ap.position_m) where = fmt::format(" at ({:.2f}, {:.2f}, {:.2f}) m", (*ap.position_m)[0],
                                           (*ap.position_m)[1], (*ap.position_m)[2]);
    const double mean_power = sampled[b] > 0 ? power[b] / static_cast<double>(sampled[b]) : 0.0;
    if (sampled[b] == 0 || snr[b].empty() || !(mean_power > 0)) {  // no row, or none heard: no power to state
      fmt::print("    /ap/{} {:<8} {} RX x {} TX{}: heard {} of {}\n", b, ap.name, ap.num_rx, ap.num_tx, where, heard[b], rows);
      continue;
    }
    fmt::print("    /ap/{} {:<8} {} RX x {} TX{}: heard {} of {}, mean power {:.1f} dB per tone and "
               "antenna pair, SNR ~ {:.1f} dB (median; both over {} sampled rows)\n",
               b, ap.name, ap.num_rx, ap.num_tx, where, heard[b], rows, power_to_db(mean_power), median(snr[b]), snr[b].size());
  }
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("inspect", "print a summary of a dataset file");
  cmd->add_option("file", *path, "dataset file (.h5)")->required();
  cmd->callback([path] { run_inspect(*path); });
}

}  // namespace csipos::app
