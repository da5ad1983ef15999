// SPDX-License-Identifier: MIT
// One entry point over the capture formats, and fingerprint surveys: a folder of captures, one
// per reference point, with a CSV giving each file's coordinates (the layout of most public CSI
// datasets).
#pragma once

#include "csipos/capture/csi_capture.h"
#include "csipos/capture/esp32.h"
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/picoscenes.h"

#include <filesystem>
#include <string>
#include <vector>

namespace csipos::capture {

enum class capture_format { nexmon, intel5300, esp32, feitcsi, picoscenes };

capture_format capture_format_from_string(const std::string& name);
std::string to_string(capture_format format);

struct capture_import_options {
  nexmon_import_options nexmon;
  intel5300_import_options intel5300;
  esp32_import_options esp32;
  feitcsi_import_options feitcsi;
  picoscenes_import_options picoscenes;
  /// Which shape to keep, of a file's frames and of files of several (a survey's, --capture's
  /// list): import_capture gives it to the importers that choose one (5300, FeitCSI, PicoScenes).
  shape_selection shape;
};

csi_capture import_capture(capture_format format, const std::filesystem::path& path, const capture_import_options& options);

/// Captures of several files as one: the rows of the kept shape (the one with the most rows, or
/// the selected) in file order; a file of another shape is left out whole, its rows counted
/// under its shape, and named in `other_shape_files` ("name: shape"), as is a file whose frames
/// were all of other shapes than its import selected.
struct combined_captures {
  csi_capture capture;
  /// Which of the inputs went in, in order.
  std::vector<bool> used;
  std::vector<std::string> other_shape_files;
};
combined_captures combine_captures(const std::vector<std::pair<std::string, csi_capture>>& files, const shape_selection& selection);

struct survey_import {
  csi_capture capture;
  int num_dims = 2;
  /// [rows, D]: each row has its file's coordinates.
  std::vector<double> positions;
  std::size_t files_used = 0;
  /// Files in the folder that the CSV does not list (skipped), sorted.
  std::vector<std::string> unlisted_files;
  /// Listed files left out for another shape than the survey's ("p7.dat: 3 x 1 antennas, ...").
  std::vector<std::string> other_shape_files;
};

/// Imports every file the coordinates CSV (header `file,x,y[,z]`; `file` relative to `folder`)
/// lists, at most `max_per_file` rows each (0: all; evenly spaced when fewer are kept). A listed
/// file that does not exist is an error naming it and the CSV line; files of the folder that are
/// not listed are skipped and returned. Files of another grid or antenna count than the kept
/// shape (combine_captures) are left out and returned, so a survey with a few files logged with
/// one TX antenna imports the others.
survey_import import_survey(capture_format format, const std::filesystem::path& folder,
                            const std::filesystem::path& coordinates_csv, const capture_import_options& options,
                            std::size_t max_per_file = 0);

}  // namespace csipos::capture
