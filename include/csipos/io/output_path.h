// SPDX-License-Identifier: MIT
// The output policy every command follows before it does any work: an output goes into an
// existing, writable directory, is not an existing directory where a file is meant, and is none
// of the command's inputs (the same file under any name, std::filesystem::equivalent). The
// writers then create a temporary file and rename it into place.
#pragma once

#include <filesystem>
#include <span>

namespace csipos::io {

/// Throws csipos::error "'<output>' is also an input ..." / "... directory '<dir>' does not exist"
/// / "... is not writable" / "... is a directory" when `output` cannot be written as a new file.
void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs);


}  // namespace csipos::io
