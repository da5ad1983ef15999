// SPDX-License-Identifier: MIT
// Which capture format a file's first bytes are: for an import that kept no row, to say "this is
// a FeitCSI file" instead of leaving the user with its first record read as damaged under
// another format's layout.
#pragma once

#include "csipos/capture/capture_import.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace csipos::capture {

/// The format whose layout the first bytes of a file hold unmistakably: a pcap or pcapng header
/// (Nexmon), a PicoScenes frame (length, magic 0x20150315), an Intel 5300 beamforming record
/// among the first records (code 0xbb with consistent antenna counts and CSI length), a FeitCSI
/// record header whose sizes agree, or an ESP32-CSI-Tool CSI_DATA line. nullopt: none of them.
std::optional<capture_format> guess_capture_format(std::span<const std::uint8_t> head);

/// The same for a file's first 64 KB; nullopt also when it cannot be read.
std::optional<capture_format> guess_capture_format(const std::filesystem::path& path);

/// How a message names a format: "a FeitCSI", "a pcap (Nexmon)", ...
std::string_view display_name(capture_format format);

/// For an import of `path` as `asked` that kept no row: "; 'PATH' reads as a FeitCSI capture
/// (csipos import feitcsi)" when its first bytes are another format's, else "".
std::string other_format_hint(capture_format asked, const std::filesystem::path& path);

}  // namespace csipos::capture
