// SPDX-License-Identifier: MIT
// A small CSV reader for the ground-truth and survey files: a header line of column names, then
// rows; `#` comments and blank lines skipped; fields optionally double-quoted. Errors name the
// file, the line and the column.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace csipos::capture {

struct csv_table {
  std::filesystem::path path;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> line_numbers;  // file line of each row

  /// Index of a column; throws csipos::error listing the columns when it is missing.
  std::size_t column(const std::string& name) const;
  /// Row r's field in column c as a finite number; throws naming file, line and column.
  double number(std::size_t r, std::size_t c) const;
};

/// Reads a CSV file with a header line; throws csipos::error for unreadable files or rows with
/// the wrong number of fields.
csv_table read_csv_table(const std::filesystem::path& path, char delimiter = ',');

}  // namespace csipos::capture
