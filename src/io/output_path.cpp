// SPDX-License-Identifier: MIT
#include "csipos/io/output_path.h"

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <unistd.h>

namespace csipos::io {

void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs) {
  namespace fs = std::filesystem;
  if (output.empty()) raise("an output file name is empty");
  std::error_code ec;
  for (const auto& in : inputs) {
    if (fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec)) {
      raise("'{}' is also an input ('{}'); write the output to another file", output.string(), in.string());
    }
  }
  if (fs::is_directory(output, ec)) raise("'{}' is a directory; name a file to write", output.string());
  const auto dir = output.has_parent_path() ? output.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) raise("cannot write '{}': directory '{}' does not exist", output.string(), dir.string());
  if (::access(dir.c_str(), W_OK) != 0) raise("cannot write '{}': directory '{}' is not writable", output.string(), dir.string());
}

std::string byte_size_text(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 6) bytes /= 1000.0, ++u;
  return u == 0 ? fmt::format("{:.0f} {}", bytes, units[u]) : fmt::format("{:.1f} {}", bytes, units[u]);
}

void check_free_space(const std::filesystem::path& output, std::uintmax_t bytes, std::string_view what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path where = fs::absolute(output, ec);
  while (!where.empty() && !fs::exists(where, ec)) where = where.parent_path();  // the folder it will be made in
  if (where.empty()) return;
  const auto space = fs::space(where, ec);
  if (ec) return;  // unknown: the writers still fail cleanly on a full disk
  if (bytes > space.available) {
    raise("cannot write '{}': {} need about {}; its file system has {} free", output.string(), what,
          byte_size_text(static_cast<double>(bytes)), byte_size_text(static_cast<double>(space.available)));
  }
}

}  // namespace csipos::io
