// SPDX-License-Identifier: MIT
// csipos import nexmon|intel5300|esp32|feitcsi|picoscenes (--capture F ... | --survey DIR --coords C.csv)
//               [--gt GT.csv [--gt-columns t,x,y[,z]] [--gt-time-unit-s U] [--gt-unit-m U]
//                [--clock-offset-s S] [--max-gap-s G] | --position X Y [Z]]
//               [format options] --out ds.h5
#include "commands.h"
#include "field_options.h"
#include "csipos/io/output_path.h"
#include "csipos/core/error.h"
#include "csipos/capture/capture_import.h"
#include "csipos/capture/format_guess.h"
#include "csipos/capture/ground_truth.h"
#include "csipos/capture/nexmon.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>

#include <algorithm>
#include <charconv>
#include <optional>
#include <sstream>
#include <string_view>

namespace csipos::app {
namespace {

struct import_options {
  std::string format, out, survey, coords, gt, gt_columns = "time,x,y", chip = "4366c0", mac, ltf = "lltf", ap_name = "AP1",
      select_antennas;
  int select_tones = 0;
  double carrier_mhz = 0.0;
  std::vector<std::string> captures;
  std::vector<double> position;
  double gt_time_unit_s = 1.0, gt_unit_m = 1.0;
  capture::alignment_config alignment;
  std::size_t max_per_file = 0;
  std::optional<int> channel;
  std::optional<double> bandwidth_mhz;
  int num_rx = 0, num_tx = 0, intel_channel = 36;
  bool q_before_i = false, keep_phy_status = false, raw = false;
};

void print_report(const std::string& what, const capture::import_report& r) { fmt::print("{}: {}\n", what, r.summary()); }

// "3x2" -> (3, 2); nullopt unless two whole numbers >= 1 around an 'x'.
std::optional<std::pair<int, int>> antenna_counts(std::string_view text) {
  const auto x = text.find_first_of("xX");
  if (x == std::string_view::npos) return std::nullopt;
  int rx = 0, tx = 0;
  const auto a = std::from_chars(text.data(), text.data() + x, rx);
  const auto b = std::from_chars(text.data() + x + 1, text.data() + text.size(), tx);
  if (a.ec != std::errc{} || a.ptr != text.data() + x || b.ec != std::errc{} || b.ptr != text.data() + text.size() || rx < 1 || tx < 1) {
    return std::nullopt;
  }
  return std::pair(rx, tx);
}

// Files left out whole for another grid or antenna count than the one kept.
void print_other_shapes(const std::vector<std::string>& files, std::size_t used) {
  if (files.empty()) return;
  fmt::print("left out {} file{} of another shape than the {} kept (--select-antennas/--select-tones choose): {}\n", files.size(),
             files.size() == 1 ? "" : "s", used, fmt::join(files, "; "));
}

// --gt-columns and the units as the ground truth's format; checked before any capture is read.
capture::ground_truth_format gt_format(const import_options& o) {
  capture::ground_truth_format g;
  std::vector<std::string> cols;
  std::stringstream ss(o.gt_columns);
  for (std::string part; std::getline(ss, part, ',');) cols.push_back(part);
  if (cols.size() != 3 && cols.size() != 4) usage("--gt-columns '{}': must be time,x,y or time,x,y,z", o.gt_columns);
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (std::find(cols.begin(), cols.begin() + static_cast<std::ptrdiff_t>(i), cols[i]) != cols.begin() + static_cast<std::ptrdiff_t>(i)) {
      usage("--gt-columns '{}': column '{}' is named twice (each of time, x, y[, z] has its own)", o.gt_columns, cols[i]);
    }
  }
  g.time_column = cols[0];
  g.x_column = cols[1];
  g.y_column = cols[2];
  if (cols.size() == 4) g.z_column = cols[3];
  g.time_unit_s = o.gt_time_unit_s;
  g.position_unit_m = o.gt_unit_m;
  return g;
}

void run_import(const import_options& o) {
  if (!o.gt.empty()) gt_format(o);  // a usage error before the captures are read
  const auto format = capture::capture_format_from_string(o.format);
  capture::capture_import_options c;
  c.nexmon.decode.chip = capture::nexmon_chip_from_string(o.chip);
  if (o.q_before_i && c.nexmon.decode.chip != capture::nexmon_chip::bcm4339 && c.nexmon.decode.chip != capture::nexmon_chip::bcm43455c0) {
    usage("--q-before-i is the int16 order of 4339 and 43455c0 firmware; --chip {} stores no int16 pairs", o.chip);
  }
  c.nexmon.decode.q_before_i = o.q_before_i;
  c.nexmon.phy_status_words = !o.keep_phy_status;
  if (!o.mac.empty()) c.nexmon.source_mac = capture::mac_from_string(o.mac);
  if (o.channel) c.nexmon.channel = *o.channel;  // any value given, checked by the importer
  if (o.bandwidth_mhz) c.nexmon.bandwidth_hz = *o.bandwidth_mhz * 1e6;
  c.nexmon.num_rx = o.num_rx;
  if (!o.select_antennas.empty()) {
    const auto counts = antenna_counts(o.select_antennas);
    if (!counts) usage("--select-antennas '{}': must be RXxTX, e.g. 3x2", o.select_antennas);
    c.shape.num_rx = counts->first;
    c.shape.num_tx = counts->second;
  }
  if (o.select_tones > 0) c.shape.num_tones = o.select_tones;
  if (o.carrier_mhz > 0) c.feitcsi.carrier_hz = o.carrier_mhz * 1e6;
  if (format == capture::capture_format::feitcsi && o.carrier_mhz <= 0) {
    fmt::print("note: FeitCSI files do not record the carrier; {:g} MHz assumed (give --carrier-mhz, the --frequency it recorded at)\n",
               c.feitcsi.carrier_hz / 1e6);
  }
  if (!o.mac.empty()) c.feitcsi.source_mac = capture::mac_from_string(o.mac);
  if (!o.mac.empty()) c.picoscenes.source_mac = capture::mac_from_string(o.mac);
  c.nexmon.num_tx = o.num_tx;
  c.intel5300.channel = o.intel_channel;
  c.intel5300.raw = o.raw;
  c.esp32.ltf = capture::esp32_ltf_from_string(o.ltf);
  if (!o.mac.empty()) c.esp32.source_mac = capture::mac_to_string(capture::mac_from_string(o.mac));
  const bool survey = !o.survey.empty();
  if (survey == !o.captures.empty()) usage("give either --capture FILE ... or --survey DIR --coords FILE");
  if (survey && o.coords.empty()) usage("--survey needs --coords (a CSV file,x,y[,z])");
  if (survey && (!o.gt.empty() || !o.position.empty())) usage("a survey's positions come from --coords; drop --gt/--position");
  if (!survey && o.gt.empty() == o.position.empty()) usage("positions come from --gt GT.csv or --position X Y [Z] (one of them)");
  if (!o.position.empty() && o.position.size() != 2 && o.position.size() != 3) {
    usage("--position has {} values; must be X Y or X Y Z", o.position.size());
  }
  for (const double v : o.position) {
    if (!std::isfinite(v)) usage("--position {}; every coordinate must be a finite number [m]", fmt::join(o.position, " "));
  }
  // One file named twice (or by two names) would import its rows twice, each with its position.
  for (std::size_t i = 0; i < o.captures.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      std::error_code ec;
      if (o.captures[i] == o.captures[j] || std::filesystem::equivalent(o.captures[i], o.captures[j], ec)) {
        usage("--capture '{}' is given twice (as '{}'); its rows would be imported twice", o.captures[i], o.captures[j]);
      }
    }
  }
  std::vector<std::filesystem::path> inputs(o.captures.begin(), o.captures.end());
  for (const auto* f : {&o.gt, &o.coords}) {
    if (!f->empty()) inputs.emplace_back(*f);
  }
  io::check_output_path(o.out, inputs, io::output_kind::dataset);
  capture::csi_capture capture;
  std::vector<double> positions;
  int num_dims = 2;
  std::string no_row_hints;  // of files that gave no row and are another format's
  if (survey) {
    auto s = capture::import_survey(format, o.survey, o.coords, c, o.max_per_file);
    fmt::print("survey '{}': {} files listed in '{}'", o.survey, s.files_used + s.other_shape_files.size(), o.coords);
    if (!s.unlisted_files.empty()) fmt::print("; skipped {} unlisted: {}", s.unlisted_files.size(), fmt::join(s.unlisted_files, ", "));
    fmt::print("\n");
    print_other_shapes(s.other_shape_files, s.files_used);
    capture = std::move(s.capture);
    positions = std::move(s.positions);
    num_dims = s.num_dims;
  } else {
    std::vector<std::pair<std::string, capture::csi_capture>> files;
    for (const auto& f : o.captures) {
      files.emplace_back(f, capture::import_capture(format, f, c));
      print_report(f, files.back().second.report);
      if (files.back().second.num_rows() == 0) no_row_hints += capture::other_format_hint(format, f);
    }
    auto combined = capture::combine_captures(files, c.shape);
    print_other_shapes(combined.other_shape_files, files.size() - combined.other_shape_files.size());
    capture = std::move(combined.capture);
    if (!o.gt.empty()) {
      const auto g = gt_format(o);
      const auto truth = capture::read_ground_truth(o.gt, g);
      const auto a = capture::align_to_ground_truth(capture.time_s, truth, o.alignment);
      fmt::print("ground truth '{}': {} samples over {:.1f} s; aligned {} of {} CSI rows (clock offset {} s), dropped {} "
                 "outside its coverage and {} in gaps > {} s\n",
                 o.gt, truth.time_s.size(), truth.time_s.back() - truth.time_s.front(), a.rows.size(), capture.num_rows(),
                 o.alignment.clock_offset_s, a.outside_coverage, a.in_gaps, o.alignment.max_gap_s);
      auto kept = capture::select_rows(capture, a.rows);
      if (a.outside_coverage) kept.report.drop("outside the ground truth's coverage", a.outside_coverage);
      if (a.in_gaps) kept.report.drop("in a ground-truth gap", a.in_gaps);
      capture = std::move(kept);
      positions = a.positions;
      num_dims = truth.num_dims;
    } else {
      num_dims = static_cast<int>(o.position.size());
      for (std::size_t i = 0; i < capture.num_rows(); ++i) positions.insert(positions.end(), o.position.begin(), o.position.end());
    }
  }
  if (capture.num_rows() == 0) {
    raise("cannot write '{}': no rows to write ({}{}){}", o.out, capture.report.summary(),
          c.shape.text() == "any shape" ? "" : "; the selected shape is " + c.shape.text(), no_row_hints);
  }
  capture::write_capture_dataset(o.out, capture, positions, num_dims, o.ap_name, "csipos 0.1.0 import " + o.format);
  fmt::print("wrote '{}': {} row{}, {} x {} antennas, W = {} ({} trained tones), {:.0f} MHz at {:.3f} GHz; {}\n", o.out,
             capture.num_rows(), capture.num_rows() == 1 ? "" : "s", capture.num_rx, capture.num_tx,
             capture.numerology.num_subcarriers,
             capture.numerology.used_subcarriers.size(), capture.numerology.bandwidth_hz / 1e6,
             capture.numerology.carrier_hz / 1e9, capture.report.summary());
}

}  // namespace

void add_import_command(CLI::App& app) {
  auto o = std::make_shared<import_options>();
  auto* cmd = add_sibling_subcommand(app, "import");
  cmd->add_option("format", o->format, "nexmon, intel5300, esp32, feitcsi or picoscenes")->required();
  cmd->add_option("--capture", o->captures, "capture file (repeat to concatenate)");
  cmd->add_option("--survey", o->survey, "folder of captures, one per reference point");
  cmd->add_option("--coords", o->coords, "survey coordinates: CSV with header file,x,y[,z]");
  cmd->add_option("--max-per-file", o->max_per_file, "survey: keep at most this many rows per file (0: all)");
  cmd->add_option("--gt", o->gt, "ground-truth CSV (motion capture)");
  cmd->add_option("--gt-columns", o->gt_columns, "its time and position columns")->capture_default_str();
  const field_info positive{.min = 0.0, .min_open = true}, finite{};
  cmd->add_option("--gt-time-unit-s", o->gt_time_unit_s, "seconds per time unit (0.001: ms)")
      ->capture_default_str()
      ->check(range_check(positive));
  cmd->add_option("--gt-unit-m", o->gt_unit_m, "metres per position unit (0.001: mm)")->capture_default_str()->check(range_check(positive));
  cmd->add_option("--clock-offset-s", o->alignment.clock_offset_s, "added to CSI times to get ground-truth time")
      ->capture_default_str()
      ->check(range_check(finite));
  cmd->add_option("--max-gap-s", o->alignment.max_gap_s, "longest ground-truth gap interpolated over")
      ->capture_default_str()
      ->check(range_check(positive));
  cmd->add_option("--position", o->position, "fixed position X Y [Z] of every row (no ground truth)");
  cmd->add_option("--out", o->out, "dataset file to write")->required();
  cmd->add_option("--ap-name", o->ap_name, "name of the receiver in the dataset")->capture_default_str();
  cmd->add_option("--select-antennas", o->select_antennas,
                  "of frames or files of several shapes, keep RXxTX (default: the most frequent shape)");
  cmd->add_option("--select-tones", o->select_tones, "of several shapes, keep the one with this many trained tones")
      ->check(at_least(1));
  cmd->add_option("--mac", o->mac, "keep only this transmitter (aa:bb:cc:dd:ee:ff)");
  cmd->add_option("--chip", o->chip, "nexmon: 4339, 43455c0, 4358 or 4366c0")->capture_default_str();
  cmd->add_flag("--q-before-i", o->q_before_i, "nexmon: int16 Q before I (43455c0 firmware before mid-2020)");
  cmd->add_flag("--keep-phy-status-words", o->keep_phy_status, "nexmon: trust CSI words 0..2 / 28..30 (pre-2020 firmware)");
  const field_info wifi_channel{.min = 1, .max = 196};
  cmd->add_option("--channel", o->channel, "nexmon: keep only this channel")->check(range_check(wifi_channel));
  cmd->add_option("--bandwidth-mhz", o->bandwidth_mhz, "nexmon: keep only this bandwidth");
  cmd->add_option("--rx", o->num_rx, "nexmon: RX cores per frame (default: from the capture)");
  cmd->add_option("--tx", o->num_tx, "nexmon: spatial streams per frame (default: from the capture)");
  cmd->add_option("--intel-channel", o->intel_channel, "intel5300: the capture's Wi-Fi channel (sets the carrier)")
      ->capture_default_str()
      ->check(range_check(wifi_channel));
  cmd->add_flag("--raw", o->raw, "intel5300: keep raw int8 CSI instead of get_scaled_csi's");
  cmd->add_option("--ltf", o->ltf, "esp32: lltf or htltf")->capture_default_str();
  cmd->add_option("--carrier-mhz", o->carrier_mhz, "feitcsi: the capture's centre frequency (the file does not record it; default 5180)")
      ->check(at_least(1));
  cmd->callback([o] { run_import(*o); });
}

}  // namespace csipos::app
