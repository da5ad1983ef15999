// SPDX-License-Identifier: MIT
#include "csipos/capture/capture_import.h"

#include "csipos/core/error.h"
#include "csipos/capture/csv_table.h"
#include "csipos/capture/format_guess.h"
#include "csipos/capture/ground_truth.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <set>

namespace csipos::capture {

capture_format capture_format_from_string(const std::string& name) {
  if (name == "nexmon") return capture_format::nexmon;
  if (name == "intel5300") return capture_format::intel5300;
  if (name == "esp32") return capture_format::esp32;
  if (name == "feitcsi") return capture_format::feitcsi;
  if (name == "picoscenes") return capture_format::picoscenes;
  raise("unknown capture format '{}'; must be nexmon, intel5300, esp32, feitcsi or picoscenes", name);
}

std::string to_string(capture_format f) {
  switch (f) {
    case capture_format::nexmon: return "nexmon";
    case capture_format::intel5300: return "intel5300";
    case capture_format::esp32: return "esp32";
    case capture_format::feitcsi: return "feitcsi";
    case capture_format::picoscenes: return "picoscenes";
  }
  return "?";
}

namespace {

// An importer's options with the shape to keep of its frames: the one selection of every format.
template <typename Options>
Options with_shape(Options options, const shape_selection& shape) {
  options.shape = shape;
  return options;
}

}  // namespace

csi_capture import_capture(capture_format format, const std::filesystem::path& path, const capture_import_options& o) {
  switch (format) {
    case capture_format::nexmon:
      try {  // libpcap refuses a file that is no pcap ("unknown file format"): say what it is
        return import_nexmon(path, o.nexmon);
      } catch (const error& e) {
        if (const auto hint = other_format_hint(format, path); !hint.empty()) raise("{}{}", e.what(), hint);
        throw;
      }
    case capture_format::intel5300: return import_intel5300(path, with_shape(o.intel5300, o.shape));
    case capture_format::esp32: return import_esp32(path, o.esp32);
    case capture_format::feitcsi: return import_feitcsi(path, with_shape(o.feitcsi, o.shape));
    case capture_format::picoscenes: return import_picoscenes(path, with_shape(o.picoscenes, o.shape));
  }
  raise("unknown capture format");
}

combined_captures combine_captures(const std::vector<std::pair<std::string, csi_capture>>& files, const shape_selection& selection) {
  std::vector<std::pair<capture_shape, std::size_t>> shapes;
  for (const auto& [name, c] : files) {
    if (c.num_rows() == 0) continue;  // nothing kept: no shape to speak of
    const auto s = shape_of(c);
    const auto it = std::find_if(shapes.begin(), shapes.end(), [&](const auto& e) { return e.first == s; });
    if (it == shapes.end()) shapes.emplace_back(s, c.num_rows());
    else it->second += c.num_rows();
  }
  combined_captures out;
  out.used.assign(files.size(), false);
  if (shapes.empty()) {  // no rows anywhere: keep the counts
    for (const auto& [name, c] : files) out.capture.report.merge(c.report);
    return out;
  }
  const auto kept = select_shape(shapes, selection);
  for (std::size_t k = 0; k < files.size(); ++k) {
    const auto& [name, c] = files[k];
    if (c.num_rows() == 0) {  // its counts only; named when all its frames were of other shapes
      out.capture.report.merge(c.report);
      std::vector<std::string> shapes_of_file;
      for (const auto& [reason, count] : c.report.dropped) {
        if (reason.starts_with(other_shape_prefix)) shapes_of_file.push_back(reason.substr(other_shape_prefix.size()));
      }
      if (shapes_of_file.empty()) {
        out.used[k] = true;
      } else {
        out.other_shape_files.push_back(name + ": " + fmt::format("{}", fmt::join(shapes_of_file, "; ")));
      }
      continue;
    }
    if (shape_of(c) != kept) {  // also every file when none has the selected shape
      auto report = c.report;
      report.rows_kept = 0;
      report.drop(other_shape_reason(shape_of(c)), c.num_rows());
      out.capture.report.merge(report);
      out.other_shape_files.push_back(name + ": " + label(shape_of(c)));
      continue;
    }
    append_capture(out.capture, c, name);
    out.used[k] = true;
  }
  return out;
}

survey_import import_survey(capture_format format, const std::filesystem::path& folder,
                            const std::filesystem::path& coordinates_csv, const capture_import_options& options,
                            std::size_t max_per_file) {
  if (!std::filesystem::is_directory(folder)) raise("survey folder '{}' is not a directory", folder.string());
  const auto t = read_csv_table(coordinates_csv);
  const std::size_t c_file = t.column("file"), c_x = t.column("x"), c_y = t.column("y");
  const bool has_z = std::find(t.columns.begin(), t.columns.end(), "z") != t.columns.end();
  survey_import s;
  s.num_dims = has_z ? 3 : 2;
  // One file's rows, at most max_per_file of them, evenly spaced.
  const auto load = [&](const std::filesystem::path& path, const capture_import_options& o) {
    auto capture = import_capture(format, path, o);
    if (max_per_file > 0 && capture.num_rows() > max_per_file) {
      std::vector<std::size_t> keep;
      const std::size_t n = capture.num_rows();
      for (std::size_t k = 0; k < max_per_file; ++k) keep.push_back(k * n / max_per_file);
      capture = select_rows(capture, keep);
      capture.report.drop("beyond --max-per-file", n - max_per_file);
    }
    return capture;
  };
  std::set<std::string> listed;
  std::vector<std::pair<std::string, csi_capture>> files;
  std::vector<std::vector<double>> coordinates;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& name = t.rows[r][c_file];
    const auto path = folder / name;
    if (!std::filesystem::is_regular_file(path)) {
      std::error_code ec;
      const auto status = std::filesystem::status(path, ec);
      raise("'{}' line {}: '{}' {} in '{}'", coordinates_csv.string(), t.line_numbers[r], name,
            !std::filesystem::exists(status)     ? "does not exist"
            : std::filesystem::is_directory(status) ? "is a directory, not a capture file"
                                                    : "is not a regular file (a device, pipe or socket)",
            folder.string());
    }
    if (!listed.insert(name).second) {
      raise("'{}' line {}: '{}' is listed twice", coordinates_csv.string(), t.line_numbers[r], name);
    }
    std::vector<double> xyz{t.number(r, c_x), t.number(r, c_y)};
    if (has_z) xyz.push_back(t.number(r, t.column("z")));
    files.emplace_back(name, load(path, options));
    coordinates.push_back(std::move(xyz));
  }
  // Each file kept its own most frequent shape; the survey's is the one with the most frames
  // over all files, counting the frames files dropped for it. A file that kept another shape but
  // has frames of the survey's is read again for those, so its point is not lost.
  std::vector<std::pair<capture_shape, std::size_t>> totals;
  for (const auto& [name, c] : files) {
    if (c.num_rows() == 0) continue;
    const auto shape = shape_of(c);
    if (std::none_of(totals.begin(), totals.end(), [&](const auto& e) { return e.first == shape; })) totals.emplace_back(shape, 0);
  }
  for (auto& [shape, count] : totals) {
    for (const auto& [name, c] : files) {
      if (c.num_rows() > 0 && shape_of(c) == shape) {
        count += c.num_rows();
      } else if (const auto it = c.report.dropped.find(other_shape_reason(shape)); it != c.report.dropped.end()) {
        count += max_per_file > 0 ? std::min(it->second, max_per_file) : it->second;
      }
    }
  }
  shape_selection exactly = options.shape;
  if (const auto kept = select_shape(totals, options.shape)) {
    exactly = {.num_rx = kept->num_rx, .num_tx = kept->num_tx, .num_tones = static_cast<int>(kept->used_subcarriers.size())};
    auto again = options;
    again.shape = exactly;
    for (std::size_t k = 0; k < files.size(); ++k) {
      const auto& c = files[k].second;
      if ((c.num_rows() == 0 || shape_of(c) != *kept) && c.report.dropped.contains(other_shape_reason(*kept))) {
        files[k].second = load(folder / files[k].first, again);
      }
    }
  }
  auto combined = combine_captures(files, exactly);
  for (std::size_t k = 0; k < files.size(); ++k) {
    if (!combined.used[k]) continue;
    for (std::size_t i = 0; i < files[k].second.num_rows(); ++i) {
      s.positions.insert(s.positions.end(), coordinates[k].begin(), coordinates[k].end());
    }
    ++s.files_used;
  }
  s.capture = std::move(combined.capture);
  s.other_shape_files = std::move(combined.other_shape_files);
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const auto name = entry.path().filename().string();
    if (!listed.contains(name) && entry.path() != std::filesystem::absolute(coordinates_csv) &&
        entry.path().filename() != coordinates_csv.filename()) {
      s.unlisted_files.push_back(name);
    }
  }
  std::sort(s.unlisted_files.begin(), s.unlisted_files.end());
  return s;
}

}  // namespace csipos::capture
