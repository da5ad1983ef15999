// SPDX-License-Identifier: MIT
// A dataset's content identity, as derived files (predictions, features, NN-fusion weights,
// checkpoints) record it and the commands that combine them compare it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace csipos::io {

class dataset_reader;

/// The version of dataset_fingerprint that files written now record. Version 1 (files written
/// before fingerprint_version existed, which therefore lack the attribute) hashed with an offset
/// basis a digit short of FNV-1a's (core/fnv1a.h, fnv1a_legacy_offset); version 2 is FNV-1a.
inline constexpr int fingerprint_version = 2;

/// The content identity of a dataset: its row count and a hash (FNV-1a) of its positions, e.g.
/// "4000 rows, positions fnv1a 3f2a...". Derived files record it with its version; commands that
/// combine them compare it, recomputed in the version the file records, so a file renamed or
/// copied keeps its identity and another dataset never has it. Throws for an unknown version.
std::string dataset_fingerprint(const dataset_reader& reader, int version = fingerprint_version);

/// The version a file's `fingerprint_version` attribute gives, checked: absent (a file from
/// before versions) is 1; anything but 1 .. fingerprint_version throws, naming `where`.
int checked_fingerprint_version(std::optional<std::int64_t> recorded, const std::string& where);

}  // namespace csipos::io
