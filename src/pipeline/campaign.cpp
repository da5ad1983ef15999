// SPDX-License-Identifier: MIT
#include "csipos/pipeline/campaign.h"

#include "csipos/io/output_path.h"

#include "csipos/core/error.h"
#include "csipos/io/dataset.h"

#include <algorithm>
#include <chrono>
#include <optional>

namespace csipos::pipeline {

namespace {

// Refuses a campaign whose files would not fit on the disk before any row is planned: the
// paths and poses alone are proportional to the rows, so 10^12 rows would fail on memory first.
void check_disk_space(const io::dataset_header& header, double rows, const std::filesystem::path& dir) {
  double bytes_per_row = 8.0 * header.num_dims + 8.0;  // position and time
  for (const auto& ap : header.aps) {
    bytes_per_row += 8.0 * header.numerology.num_subcarriers * ap.num_rx * ap.num_tx + 1.0;  // complex64 CSI, valid
  }
  const double need = bytes_per_row * rows;  // in double: the row counts' sum may not fit a size_t
  std::error_code ec;
  auto existing = std::filesystem::absolute(dir, ec);  // the directory may not exist yet
  while (!existing.empty() && !std::filesystem::exists(existing, ec) && existing != existing.parent_path()) {
    existing = existing.parent_path();
  }
  const auto space = std::filesystem::space(existing, ec);
  if (ec) return;  // unknown: let the writer report what happens
  const double available = static_cast<double>(space.available);
  if (need > available) {
    const auto size = [](double b) {
      const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
      int u = 0;
      while (b >= 1000 && u < 6) b /= 1000, ++u;
      return fmt::format("{:.3g} {}", b, units[u]);
    };
    raise("{:.0f} rows need about {} in '{}', which has {} free; simulate fewer rows or write elsewhere", rows, size(need),
          dir.string(), size(available));
  }
}

}  // namespace

campaign_summary simulate_campaign(const campaign_request& request) {
  const auto start = std::chrono::steady_clock::now();
  validate(request);  // before anything touches the disk (pipeline/campaign.h)
  auto header = campaign_header(request.scenario);
  check_disk_space(header, static_cast<double>(request.num_train) + static_cast<double>(request.num_test), request.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(request.out_dir, ec);
  if (ec) raise("cannot create directory '{}': {}", request.out_dir.string(), ec.message());
  header.created_by = request.created_by;

  campaign_summary summary;
  summary.train_path = request.out_dir / "train.h5";
  summary.test_path = request.out_dir / "test.h5";
  for (const auto& path : {summary.train_path, summary.test_path}) io::check_output_path(path, {}, io::output_kind::dataset);  // no link or device replaced
  // One file at a time: train.h5 is committed before test.h5 is begun, as the rows come.
  std::optional<io::dataset_writer> writer;
  std::optional<campaign_split> writing;
  simulate_campaign_rows(request, [&](campaign_split split, std::size_t, const io::dataset_chunk& chunk) {
    if (writing != split) {
      if (writer) writer->commit();
      writer.emplace(split == campaign_split::train ? summary.train_path : summary.test_path, header);
      writing = split;
    }
    writer->append(chunk);
    (split == campaign_split::train ? summary.num_train : summary.num_test) += chunk.num_samples;
  });
  writer->commit();
  summary.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace csipos::pipeline
