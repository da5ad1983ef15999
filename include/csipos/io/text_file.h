// SPDX-License-Identifier: MIT
// A whole text file (JSON, Markdown, a plot script) written atomically: `<path>.partial`, removed
// on an error or a signal (core/partial_files.h), then renamed into place.
#pragma once

#include <filesystem>
#include <string>

namespace csipos::io {

/// Writes `text` to `path`; throws csipos::error "cannot write '<path>'..." and leaves no
/// partial file when it cannot.
void write_text_file(const std::filesystem::path& path, const std::string& text);

}  // namespace csipos::io
