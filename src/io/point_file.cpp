// SPDX-License-Identifier: MIT
#include "csipos/io/point_file.h"

#include "csipos/core/error.h"
#include "hdf5_support_impl.h"

#include <algorithm>
#include <charconv>
#include <optional>
#include <fstream>
#include <string>

namespace csipos::io {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  for (char c : line) {
    if (c == ',' || c == ';' || c == '\t') {
      fields.push_back(field);
      field.clear();
    } else if (c != ' ' && c != '\r') {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}

bool parse_number(const std::string& s, double& out) {
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end;
}

point_list read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) raise("cannot read '{}': no such file or not readable", path.string());
  point_list out;
  out.num_dims = 0;
  std::string line;
  std::size_t line_number = 0;
  bool first_content = true;
  // A header naming x and y (and z) columns selects them: a survey's `file,x,y` reads as its points.
  std::vector<std::size_t> columns;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto fields = split(line);
    double v = 0.0;
    if (first_content && !parse_number(fields[0], v)) {  // a header line
      first_content = false;
      const auto named = [&](const char* name) {
        const auto it = std::find(fields.begin(), fields.end(), name);
        return it == fields.end() ? std::optional<std::size_t>() : std::optional(static_cast<std::size_t>(it - fields.begin()));
      };
      const auto x = named("x"), y = named("y"), z = named("z");
      const std::size_t coordinates = z ? 3 : 2;
      if (x && y) {  // read by name, in any order ("y,x" too) and among other columns
        columns = {*x, *y};
        if (z) columns.push_back(*z);
      } else if (x || y || z) {
        raise("cannot read '{}': its header names {}; a header names x and y (and z)", path.string(), line);
      }
      continue;
    }
    first_content = false;
    if (!columns.empty()) {
      std::vector<std::string> picked;
      for (const auto c : columns) {
        if (c >= fields.size()) raise("cannot read '{}': line {} has {} fields, the header names {}", path.string(), line_number, fields.size(), c + 1);
        picked.push_back(fields[c]);
      }
      fields = std::move(picked);
    }
    const int d = static_cast<int>(fields.size());
    if (d != 2 && d != 3) {
      raise("cannot read '{}': line {} has {} fields, expected x,y or x,y,z", path.string(), line_number, d);
    }
    if (out.num_dims == 0) out.num_dims = d;
    if (d != out.num_dims) {
      raise("cannot read '{}': line {} has {} coordinates, earlier lines {}", path.string(), line_number, d, out.num_dims);
    }
    for (const auto& f : fields) {
      if (!parse_number(f, v)) raise("cannot read '{}': line {}: '{}' is not a number", path.string(), line_number, f);
      out.points.push_back(v);
    }
  }
  if (out.points.empty()) raise("cannot read '{}': no points", path.string());
  return out;
}

point_list read_hdf5(const std::filesystem::path& path) {
  hdf5::silence_library_errors();
  const std::string where = fmt::format("cannot read '{}'", path.string());
  point_list out;
  try {
    hdf5::check_input_file(path, where);
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    if (!file.nameExists("grid_points")) raise("{}: missing /grid_points", where);
    const H5::DataSet d = file.openDataSet("grid_points");
    const auto dims = hdf5::dims_of(d);
    if (dims.size() != 2 || (dims[1] != 2 && dims[1] != 3) || d.getTypeClass() != H5T_FLOAT) {
      raise("{}: /grid_points must be a float array [K, 2] or [K, 3]", where);
    }
    out.num_dims = static_cast<int>(dims[1]);
    out.points.resize(dims[0] * dims[1]);
    if (!out.points.empty()) d.read(out.points.data(), H5::PredType::NATIVE_DOUBLE);
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
  return out;
}

}  // namespace

point_list read_point_file(const std::filesystem::path& path) {
  const auto ext = path.extension().string();
  if (ext == ".csv" || ext == ".txt") return read_csv(path);
  if (ext == ".h5" || ext == ".hdf5") return read_hdf5(path);
  raise("cannot read '{}': unknown grid file type '{}' (use .csv or .h5)", path.string(), ext);
}

}  // namespace csipos::io
