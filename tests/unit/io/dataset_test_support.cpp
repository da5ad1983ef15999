// SPDX-License-Identifier: MIT
#include "dataset_test_support.h"

#include <unistd.h>

#include <atomic>

namespace csipos::io::testing_support {

temp_dir::temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("csipos-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

temp_dir::~temp_dir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

dataset_header small_header() {
  dataset_header h;
  h.numerology = vht_numerology(20e6, 5.21e9);
  h.num_dims = 2;
  h.aps = {ap_info{"AP1", 4, 2, std::array<double, 3>{0.0, 1.0, 1.5}}, ap_info{"AP2", 3, 1, {}}};
  h.scenario = "unit-test";
  h.created_by = "csipos tests";
  h.has_time = true;
  h.has_valid = true;
  h.area_min_m = {0.0, 0.0};
  h.area_max_m = {2.5, 3.8};
  return h;
}

dataset_chunk random_chunk(const dataset_header& header, std::size_t n, std::uint64_t seed) {
  rng r(seed);
  dataset_chunk c = make_chunk(header, n);
  for (auto& p : c.positions) p = r.uniform(0.0, 3.0);
  for (std::size_t i = 0; i < c.time_s.size(); ++i) c.time_s[i] = 0.05 * static_cast<double>(i);
  for (auto& ap : c.csi) {
    for (auto& x : ap) x = cf32(r.complex_normal());
  }
  for (auto& v : c.valid) {
    for (auto& flag : v) flag = static_cast<std::uint8_t>(r.uniform_index(2));
  }
  return c;
}

dataset_chunk write_random_dataset(const std::filesystem::path& path, const dataset_header& header,
                                   std::size_t num_chunks, std::size_t rows_per_chunk) {
  dataset_chunk all = make_chunk(header, 0);
  dataset_writer writer(path, header, /*chunk_rows=*/7);
  for (std::size_t k = 0; k < num_chunks; ++k) {
    const auto c = random_chunk(header, rows_per_chunk, 100 + k);
    writer.append(c);
    all.num_samples += c.num_samples;
    all.positions.insert(all.positions.end(), c.positions.begin(), c.positions.end());
    all.time_s.insert(all.time_s.end(), c.time_s.begin(), c.time_s.end());
    for (std::size_t b = 0; b < c.csi.size(); ++b) {
      all.csi[b].insert(all.csi[b].end(), c.csi[b].begin(), c.csi[b].end());
      all.valid[b].insert(all.valid[b].end(), c.valid[b].begin(), c.valid[b].end());
    }
  }
  writer.commit();
  return all;
}

}  // namespace csipos::io::testing_support
