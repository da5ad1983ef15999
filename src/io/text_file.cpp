// SPDX-License-Identifier: MIT
#include "csipos/io/text_file.h"

#include "csipos/core/error.h"
#include "csipos/core/partial_files.h"

#include <fstream>

namespace csipos::io {

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  auto partial = path;
  partial += ".partial";
  const partial_registration removed_on_signal(partial);
  {
    std::ofstream out(partial, std::ios::binary);
    out << text;
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(partial, ignored);
      raise("cannot write '{}'", path.string());
    }
  }
  rename_into_place(partial, path);
}

void check_regular_input(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) raise("cannot read '{}': no such file", path.string());
  if (std::filesystem::is_directory(status)) raise("cannot read '{}': it is a directory, not a file", path.string());
  if (!std::filesystem::is_regular_file(status)) raise("cannot read '{}': not a regular file (a device, pipe or socket)", path.string());
}

std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path) {
  check_regular_input(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) raise("cannot read '{}': no such file or not readable", path.string());
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(in.tellg());
  if (size < 0) raise("cannot read '{}': not a regular file", path.string());
  in.seekg(0);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) raise("cannot read '{}': read failed", path.string());
  return bytes;
}

}  // namespace csipos::io
