// SPDX-License-Identifier: MIT
#include "csipos/capture/csv_table.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>

namespace csipos::capture {

namespace {

std::string trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string> split(const std::string& line, char delimiter) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (const char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == delimiter && !quoted) {
      out.push_back(trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  out.push_back(trim(field));
  return out;
}

}  // namespace

std::size_t csv_table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  raise("'{}' has no column '{}' (columns: {})", path.string(), name, fmt::join(columns, ", "));
}

double csv_table::number(std::size_t r, std::size_t c) const {
  const auto& s = rows[r][c];
  double v = 0.0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v)) {
    raise("'{}' line {}: column '{}' = '{}' is not a number", path.string(), line_numbers[r], columns[c], s);
  }
  return v;
}

csv_table read_csv_table(const std::filesystem::path& path, char delimiter) {
  io::check_regular_input(path);
  std::ifstream in(path);
  if (!in) raise("cannot read '{}': no such file or not readable", path.string());
  csv_table t;
  t.path = path;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto stripped = trim(line);
    if (stripped.empty() || stripped[0] == '#') continue;
    auto fields = split(line, delimiter);
    if (t.columns.empty()) {
      t.columns = std::move(fields);
      continue;
    }
    if (fields.size() != t.columns.size()) {
      raise("'{}' line {}: {} fields, the header has {}", path.string(), number, fields.size(), t.columns.size());
    }
    t.rows.push_back(std::move(fields));
    t.line_numbers.push_back(number);
  }
  if (t.columns.empty()) raise("cannot read '{}': empty (a header line is required)", path.string());
  return t;
}

}  // namespace csipos::capture
