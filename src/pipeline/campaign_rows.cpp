// SPDX-License-Identifier: MIT
// The rows of a simulated campaign, without files (pipeline/campaign.h): this translation unit
// needs no HDF5, so the Python module links it alone.
#include "csipos/pipeline/campaign.h"

#include "csipos/core/error.h"
#include "csipos/core/parallel.h"
#include "csipos/sim/campaign_paths.h"
#include "csipos/sim/channel_model.h"

#include <algorithm>

namespace csipos::pipeline {

using namespace sim;

io::dataset_header campaign_header(const scenario& s) {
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

namespace {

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

// The untrained tones carry no pilot: a dataset stores them as 0 (docs/dataset-format.md), and
// the rows handed on are the rows a file holds.
void zero_untrained_tones(const io::dataset_header& h, io::dataset_chunk& chunk) {
  const auto w = static_cast<std::size_t>(h.numerology.num_subcarriers);
  std::vector<bool> trained(w, false);
  for (const int i : h.numerology.used_subcarriers) trained[static_cast<std::size_t>(i)] = true;
  for (std::size_t b = 0; b < chunk.csi.size(); ++b) {
    const std::size_t per_tone = static_cast<std::size_t>(h.aps[b].num_rx * h.aps[b].num_tx);
    for (std::size_t i = 0; i < chunk.csi[b].size(); ++i) {
      if (!trained[(i / per_tone) % w]) chunk.csi[b][i] = cf32(0.0f);
    }
  }
}

double duration_of(std::span<const pose> poses) {
  double t = 0.0;
  for (const auto& p : poses) t = std::max(t, p.time_s);
  return t;
}

}  // namespace

void validate(const campaign_request& request) {
  validate(request.scenario);
  if (request.num_train < 1 || request.num_test < 1) {
    raise("campaign: num_train and num_test must be >= 1 (got {} and {})", request.num_train,
          request.num_test);
  }
  if (request.num_threads < 1) raise("campaign: num_threads = {}; must be >= 1", request.num_threads);
  if (request.chunk_rows < 1) raise("campaign: chunk_rows must be >= 1");
}

void simulate_campaign_rows(const campaign_request& request, const campaign_consumer& consume) {
  validate(request);
  const auto& s = request.scenario;
  const auto header = campaign_header(s);
  const auto paths = plan_paths(s, request.seed, request.num_train, request.num_test);
  const bool holdout = s.test_trajectory.kind == trajectory_kind::holdout;
  const std::size_t total = paths.train.size() + paths.test.size();
  std::size_t done = 0;

  // A holdout split is one recording (campaign 0) whose rows are dealt to two files; other test
  // paths are a separate recording (campaign 1), with people and timing of their own.
  const channel_model train_model(s, request.seed, 0,
                                  std::max(duration_of(paths.train), duration_of(paths.test)));
  const channel_model test_model(s, request.seed, holdout ? 0 : 1, duration_of(paths.test));

  // Sample indices pick each packet's impairment stream; in a holdout split the test rows are
  // numbered after the training rows, so the two files never share a stream.
  auto run = [&](campaign_split split, std::span<const pose> poses, const channel_model& model, std::uint64_t index_offset) {
    for (std::size_t first = 0; first < poses.size(); first += request.chunk_rows) {
      const std::size_t n = std::min(request.chunk_rows, poses.size() - first);
      auto chunk = io::make_chunk(header, n);
      std::vector<std::uint64_t> index(n);
      for (std::size_t i = 0; i < n; ++i) index[i] = index_offset + first + i;
      simulate_rows(model, poses.subspan(first, n), index, chunk, request.num_threads);
      zero_untrained_tones(header, chunk);
      consume(split, first, chunk);
      done += n;
      if (request.progress) request.progress(done, total);
    }
  };
  run(campaign_split::train, paths.train, train_model, 0);
  run(campaign_split::test, paths.test, test_model, holdout ? paths.train.size() : 0);
}

}  // namespace csipos::pipeline
