// SPDX-License-Identifier: MIT
#include "csipos/pipeline/feature_stream.h"

#include "csipos/core/error.h"
#include "csipos/core/parallel.h"

#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>

namespace csipos::pipeline {

std::vector<std::size_t> selected_aps(const feature_selection& s, const io::dataset_header& h, const std::string& file) {
  if (s.stacked()) {
    std::vector<std::size_t> all(h.aps.size());
    for (std::size_t b = 0; b < all.size(); ++b) all[b] = b;
    return all;
  }
  return {io::ap_index(h, *s.ap, file)};
}

std::size_t first_ap(const feature_selection& s, const io::dataset_header& h, const std::string& file) {
  return s.stacked() ? 0 : io::ap_index(h, *s.ap, file);
}

feature_selection named_selection(feature_selection s, const io::dataset_header& h, const std::string& file) {
  if (!s.ap) return s;
  const auto b = io::ap_index(h, *s.ap, file);
  const auto name = io::ap_name(h, b);
  std::size_t same = 0;
  for (std::size_t c = 0; c < h.aps.size(); ++c) same += io::ap_name(h, c) == name ? 1 : 0;
  // A file of an earlier csipos may name two APs alike (csipos match did not check): keep the index there.
  s.ap = same == 1 ? name : std::to_string(b);
  return s;
}

features::feature_config extractor_config(const feature_selection& selection) {
  auto c = selection.features;
  c.per_tx = selection.tx.has_value() || selection.stacked() || selection.features.per_tx;
  return c;
}

chunk_feature_extractor::chunk_feature_extractor(const io::dataset_header& header, const std::string& file,
                                                 const feature_selection& selection, int threads)
    : header_(&header), aps_(selected_aps(selection, header, file)), tx_(selection.tx) {
  const auto config = extractor_config(selection);
  for (auto b : aps_) {
    if (tx_ && (*tx_ < 0 || *tx_ >= header.aps[b].num_tx)) {
      raise("TX antenna {} does not exist: AP {} of '{}' has {} TX antennas", *tx_, b, file, header.aps[b].num_tx);
    }
    try {
      extractors_.push_back(std::make_unique<features::feature_extractor>(
          config, header.numerology, header.aps[b].num_rx, header.aps[b].num_tx, threads));
    } catch (const error& e) {
      raise("{}: {}", file, e.what());
    }
    num_features_ += tx_ ? extractors_.back()->features_per_tx() : extractors_.back()->num_features();
  }
}

chunk_feature_extractor::~chunk_feature_extractor() = default;

std::size_t chunk_feature_extractor::features_per_tx(std::size_t k) const {
  return extractors_.at(k)->features_per_tx();
}

void chunk_feature_extractor::extract(const io::dataset_chunk& chunk, rows& out) const {
  const std::size_t m = chunk.num_samples;
  out.values.resize(m * num_features_);
  out.keep.assign(m, 1);
  out.not_heard = out.bad = 0;
  if (aps_.size() == 1 && !tx_) {
    // One AP's whole vector: the extractor writes the rows in place.
    out.per_ap_valid.assign(m, 0);
    extractors_[0]->extract(chunk.csi[aps_[0]], m, out.values, out.per_ap_valid);
    for (std::size_t i = 0; i < m; ++i) {
      if (header_->has_valid && chunk.valid[aps_[0]][i] == 0) {
        ++out.not_heard;
        out.keep[i] = 0;
      } else if (!out.per_ap_valid[i]) {
        ++out.bad;
        out.keep[i] = 0;
      }
    }
    return;
  }
  std::size_t offset = 0;
  for (std::size_t k = 0; k < aps_.size(); ++k) {
    const auto& x = *extractors_[k];
    out.per_ap.resize(m * x.num_features());
    out.per_ap_valid.assign(m, 0);
    x.extract(chunk.csi[aps_[k]], m, out.per_ap, out.per_ap_valid);
    const std::size_t take = tx_ ? x.features_per_tx() : x.num_features();
    const std::size_t from = tx_ ? static_cast<std::size_t>(*tx_) * x.features_per_tx() : 0;
    for (std::size_t i = 0; i < m; ++i) {
      if (header_->has_valid && chunk.valid[aps_[k]][i] == 0) {
        if (out.keep[i]) ++out.not_heard;
        out.keep[i] = 0;
      } else if (!out.per_ap_valid[i]) {
        if (out.keep[i]) ++out.bad;
        out.keep[i] = 0;
      }
      std::memcpy(out.values.data() + i * num_features_ + offset, out.per_ap.data() + i * x.num_features() + from,
                  take * sizeof(float));
    }
    offset += take;
  }
}

void stream_features(const io::dataset_reader& reader, const chunk_feature_extractor& x, int threads,
                     const chunk_consumer& consume) {
  struct slot {
    std::size_t chunk_index = 0;
    io::dataset_chunk chunk;
    chunk_feature_extractor::rows rows;
  };
  const std::size_t n = reader.num_samples();
  const std::size_t num_chunks = (n + chunk_rows - 1) / chunk_rows;
  const std::size_t workers = std::min<std::size_t>(num_chunks, static_cast<std::size_t>(std::max(1, threads)));
  // Each worker reads a chunk, extracts it, and consumes every finished chunk whose turn has
  // come, then takes the next: as many threads as cores, and none waits for another's chunk. A
  // chunk finished before its turn is parked and its worker goes on in a spare slot; there is
  // one more slot than workers, so a run holds at most workers + 1 chunks. The dataset's HDF5
  // calls and whatever `consume` writes share one lock (HDF5's own lock would serialise the calls
  // anyway, in no order); chunks are consumed in row order. The CSI's bytes are copied outside it
  // (dataset_reader::read_into): held through that copy, the lock made one worker's write wait
  // for another's read.
  std::mutex io;
  std::condition_variable freed;
  std::vector<std::unique_ptr<slot>> spare;
  spare.push_back(std::make_unique<slot>());
  std::map<std::size_t, std::unique_ptr<slot>> parked;
  std::size_t next_read = 0, next_consume = 0;
  bool failed = false;
  parallel_for(workers, threads, [&](std::size_t) {
    auto s = std::make_unique<slot>();
    try {
      for (;;) {
        {
          const std::lock_guard lock(io);
          if (failed || next_read == num_chunks) return;
          s->chunk_index = next_read++;
        }
        reader.read_into(s->chunk_index * chunk_rows, chunk_rows, s->chunk, io);
        x.extract(s->chunk, s->rows);
        std::unique_lock lock(io);
        if (failed) return;
        parked.emplace(s->chunk_index, std::move(s));
        while (!parked.empty() && parked.begin()->first == next_consume) {
          auto ready = std::move(parked.begin()->second);
          parked.erase(parked.begin());
          consume(ready->chunk_index * chunk_rows, ready->chunk, ready->rows);
          ++next_consume;
          spare.push_back(std::move(ready));
        }
        freed.notify_all();
        // Nothing left to read: a chunk parked here is consumed by the worker whose chunk comes
        // before it, which is still extracting.
        if (next_read == num_chunks) return;
        freed.wait(lock, [&] { return failed || !spare.empty(); });
        if (failed) return;
        s = std::move(spare.back());
        spare.pop_back();
      }
    } catch (...) {
      {
        // Between the error and here another worker may still read and extract one chunk; none
        // is consumed after the failed one (its turn never comes).
        const std::lock_guard lock(io);
        failed = true;
      }
      freed.notify_all();
      throw;  // parallel_for rethrows the first one once every worker has stopped
    }
  });
}

feature_matrix extract_features(const io::dataset_reader& reader, const feature_selection& selection, int threads) {
  const auto& h = reader.header();
  const chunk_feature_extractor x(h, reader.path().string(), selection, 1);  // the chunks are shared out
  feature_matrix out;
  out.num_features = x.num_features();
  out.values.reserve(reader.num_samples() * out.num_features);
  out.positions.reserve(reader.num_samples() * static_cast<std::size_t>(h.num_dims));
  out.rows.reserve(reader.num_samples());
  const auto d = static_cast<std::size_t>(h.num_dims);
  stream_features(reader, x, threads, [&](std::size_t first, const io::dataset_chunk& chunk, chunk_feature_extractor::rows& rows) {
    for (std::size_t i = 0; i < chunk.num_samples; ++i) {
      if (!rows.keep[i]) {
        ++out.num_dropped;
        continue;
      }
      out.values.insert(out.values.end(), rows.values.begin() + i * out.num_features,
                        rows.values.begin() + (i + 1) * out.num_features);
      out.positions.insert(out.positions.end(), chunk.positions.begin() + i * d, chunk.positions.begin() + (i + 1) * d);
      out.rows.push_back(static_cast<std::int64_t>(first + i));
      ++out.num_rows;
    }
  });
  return out;
}

}  // namespace csipos::pipeline
