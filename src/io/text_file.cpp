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

}  // namespace csipos::io
