// SPDX-License-Identifier: MIT
#include "csipos/io/output_path.h"

#include "csipos/core/error.h"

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

}  // namespace csipos::io
