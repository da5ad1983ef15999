// SPDX-License-Identifier: MIT
#include "csipos/pipeline/campaign.h"

#include "csipos/core/error.h"
#include "csipos/core/parallel.h"
#include "csipos/io/dataset.h"
#include "csipos/sim/campaign_paths.h"
#include "csipos/sim/channel_model.h"

#include <algorithm>
#include <chrono>

namespace csipos::pipeline {

using namespace sim;
namespace {

io::dataset_header header_of(const scenario& s) {
  io::dataset_header h;
  h.numerology = numerology_of(s);
  h.num_dims = 2;
  for (const auto& ap : s.aps) {
    h.aps.push_back(io::ap_info{ap.name, ap.num_rx, s.ue.num_tx,
                                std::array<double, 3>{ap.position_m.x, ap.position_m.y,
                                                      ap.position_m.z}});
  }
  h.scenario = s.name;
  h.has_time = true;
  h.area_min_m = {s.area.x_min, s.area.y_min};
  h.area_max_m = {s.area.x_max, s.area.y_max};
  return h;
}

// Simulates one chunk of a campaign: row i is the packet at poses[i] with stream sample_index[i].
void simulate_rows(const channel_model& model, std::span<const pose> poses,
                   std::span<const std::uint64_t> sample_index, io::dataset_chunk& chunk,
                   int num_threads) {
  const auto& s = model.config();
  const auto w = static_cast<std::size_t>(model.numerology().num_subcarriers);
  parallel_for(poses.size(), num_threads, [&](std::size_t i) {
    thread_local ray_set scratch;
    chunk.positions[2 * i] = poses[i].x_m;
    chunk.positions[2 * i + 1] = poses[i].y_m;
    chunk.time_s[i] = poses[i].time_s;
    for (std::size_t b = 0; b < s.aps.size(); ++b) {
      const std::size_t row = w * static_cast<std::size_t>(s.aps[b].num_rx * s.ue.num_tx);
      model.measured_csi(b, poses[i], sample_index[i],
                         std::span<cf32>(chunk.csi[b]).subspan(i * row, row), scratch);
    }
  });
}

double duration_of(std::span<const pose> poses) {
  double t = 0.0;
  for (const auto& p : poses) t = std::max(t, p.time_s);
  return t;
}

}  // namespace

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
  const auto& s = request.scenario;
  validate(s);
  if (request.num_train < 1 || request.num_test < 1) {
    raise("campaign: num_train and num_test must be >= 1 (got {} and {})", request.num_train,
          request.num_test);
  }
  if (request.num_threads < 1) raise("campaign: num_threads = {}; must be >= 1", request.num_threads);
  if (request.chunk_rows < 1) raise("campaign: chunk_rows must be >= 1");

  auto header = header_of(s);
  check_disk_space(header, static_cast<double>(request.num_train) + static_cast<double>(request.num_test), request.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(request.out_dir, ec);
  if (ec) raise("cannot create directory '{}': {}", request.out_dir.string(), ec.message());
  const auto paths = plan_paths(s, request.seed, request.num_train, request.num_test);
  const bool holdout = s.test_trajectory.kind == trajectory_kind::holdout;
  header.created_by = request.created_by;

  campaign_summary summary;
  summary.train_path = request.out_dir / "train.h5";
  summary.test_path = request.out_dir / "test.h5";
  const std::size_t total = paths.train.size() + paths.test.size();
  std::size_t done = 0;

  // A holdout split is one recording (campaign 0) whose rows are dealt to two files; other test
  // paths are a separate recording (campaign 1), with people and timing of their own.
  const channel_model train_model(s, request.seed, 0,
                                  std::max(duration_of(paths.train), duration_of(paths.test)));
  const channel_model test_model(s, request.seed, holdout ? 0 : 1, duration_of(paths.test));

  // Sample indices pick each packet's impairment stream; in a holdout split the test rows are
  // numbered after the training rows, so the two files never share a stream.
  auto write = [&](const std::filesystem::path& path, std::span<const pose> poses,
                   const channel_model& model, std::uint64_t index_offset) {
    io::dataset_writer writer(path, header);
    for (std::size_t first = 0; first < poses.size(); first += request.chunk_rows) {
      const std::size_t n = std::min(request.chunk_rows, poses.size() - first);
      auto chunk = io::make_chunk(header, n);
      std::vector<std::uint64_t> index(n);
      for (std::size_t i = 0; i < n; ++i) index[i] = index_offset + first + i;
      simulate_rows(model, poses.subspan(first, n), index, chunk, request.num_threads);
      writer.append(chunk);
      done += n;
      if (request.progress) request.progress(done, total);
    }
    writer.commit();
  };
  write(summary.train_path, paths.train, train_model, 0);
  write(summary.test_path, paths.test, test_model, holdout ? paths.train.size() : 0);

  summary.num_train = paths.train.size();
  summary.num_test = paths.test.size();
  summary.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace csipos::pipeline
