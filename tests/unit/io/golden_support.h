// SPDX-License-Identifier: MIT
// Reading the fixtures' reference decodings (../shared/fixtures/*.golden.h5: complex float64 as
// h5py's {r, i} compound) for the importer tests.
#pragma once

#include <complex>
#include <filesystem>
#include <string>
#include <vector>

namespace csipos::io::testing_support {

inline const std::filesystem::path fixtures_dir{CSIPOS_FIXTURES_DIR};

struct golden_array {
  std::vector<unsigned long long> dims;
  std::vector<std::complex<double>> values;  // row-major
};

/// A complex dataset at `path` inside `file`.
golden_array read_golden_complex(const std::filesystem::path& file, const std::string& path);
/// A real (numeric) dataset at `path`, converted to double.
std::vector<double> read_golden_real(const std::filesystem::path& file, const std::string& path,
                                     std::vector<unsigned long long>* dims = nullptr);
/// Names of the root groups of `file` (sorted).
std::vector<std::string> golden_groups(const std::filesystem::path& file);

}  // namespace csipos::io::testing_support
