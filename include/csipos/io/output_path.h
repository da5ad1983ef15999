// SPDX-License-Identifier: MIT
// The output policy every command follows before it does any work: an output goes into an
// existing, writable directory, is not an existing directory where a file is meant, and is none
// of the command's inputs (the same file under any name, std::filesystem::equivalent). The
// writers then create a temporary file and rename it into place.
#pragma once

#include <filesystem>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace csipos::io {

/// Throws csipos::error "'<output>' is also an input ..." / "... directory '<dir>' does not exist"
/// / "... is not writable" / "... is a directory" when `output` cannot be written as a new file.
void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs);

/// Throws csipos::error "cannot write '<output>': <what> need about 16.5 TB; its file system has
/// 120 GB free" when `bytes` will not fit where `output` (a file or folder, existing or not)
/// goes: refused before the work, not found out hours into it.
void check_free_space(const std::filesystem::path& output, std::uintmax_t bytes, std::string_view what);

/// "16.5 TB", "120 MB": a byte count for messages.
std::string byte_size_text(double bytes);

}  // namespace csipos::io
