// SPDX-License-Identifier: MIT
// Whole files: a text file (JSON, Markdown, a plot script) written atomically (`<path>.partial`,
// removed on an error or a signal (core/partial_files.h), then renamed into place), and a file's
// bytes read at once (the capture importers, a checkpoint's identity).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace csipos::io {

/// Writes `text` to `path`; throws csipos::error "cannot write '<path>'..." and leaves no
/// partial file when it cannot.
void write_text_file(const std::filesystem::path& path, const std::string& text);

/// The whole file; throws csipos::error naming an unreadable file.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path);

/// Throws csipos::error "cannot read '<path>': no such file" / "it is a directory, not a file" /
/// "not a regular file (a device, pipe or socket)" - checked before opening, which would block
/// on a FIFO until a writer came.
void check_regular_input(const std::filesystem::path& path);

}  // namespace csipos::io
