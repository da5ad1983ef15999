// SPDX-License-Identifier: MIT
// csipos features --in data.h5 --out feats.h5 [--features autocorr|autocorr-freq|beamspace]
//   [--delay ls|ifft] [--per-tx] [--ap B|all] [--compact] [--taps C] [--first-tap K]
#include "commands.h"
#include "field_options.h"
#include "csipos/io/output_path.h"
#include "csipos/core/error.h"
#include "csipos/core/heap_policy.h"
#include "csipos/pipeline/feature_stream.h"
#include "csipos/io/dataset.h"
#include "csipos/io/feature_file.h"
#include "progress_bar.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

namespace csipos::app {

namespace {

struct features_options {
  std::string in, out;
  int threads = 0;
  /// The features and the AP, declared by their field lists; defaults: the paper's features of the first AP.
  pipeline::feature_selection selection;
};

void run_features(const features_options& o) {
  const auto start = std::chrono::steady_clock::now();
  use_one_arena();  // before the workers start (core/heap_policy.h)
  const std::filesystem::path inputs[] = {o.in};
  io::check_output_path(o.out, inputs, io::output_kind::features);
  const io::dataset_reader reader(o.in);
  const auto& h = reader.header();
  // Which APs: one, or all stacked (each (AP, TX) vector normalised alone, docs/features.md).
  const auto& selection = o.selection;
  const auto config = pipeline::extractor_config(selection);
  const int threads = thread_count(o.threads);
  // One thread per chunk: stream_features shares the chunks out to `threads` workers.
  // Checked against the dataset (the taps against its tones): said with the flags, still exit 1.
  const auto extractor = [&] {
    try {
      return pipeline::chunk_feature_extractor(h, o.in, selection, 1);
    } catch (const error& e) {
      raise("{}", with_flags(e.what(), config, "feature_config"));
    }
  }();
  const auto& aps = extractor.aps();
  const std::size_t row_features = extractor.num_features();

  io::feature_file_header fh;
  fh.type = features::to_string(config.type);
  fh.delay = features::to_string(config.delay);
  fh.cp_length = features::resolved_num_taps(config, h.numerology);
  fh.first_tap = config.first_tap;
  fh.num_rx = h.aps[aps[0]].num_rx;
  fh.num_tx = h.aps[aps[0]].num_tx;
  fh.ap = aps.size() == 1 ? static_cast<int>(aps[0]) : -1;
  fh.per_tx = config.per_tx;
  fh.compact = config.compact;
  fh.num_dims = h.num_dims;
  fh.source = o.in;
  fh.source_fingerprint = io::dataset_fingerprint(reader);
  if (aps.size() == 1 && config.per_tx) {
    fh.row_shape = {static_cast<std::size_t>(fh.num_tx), extractor.features_per_tx(0)};
  } else {
    fh.row_shape = {row_features};
  }
  const std::size_t n = reader.num_samples();
  if (n == 0) raise("'{}' has no rows", o.in);
  io::feature_writer writer(o.out, fh);

  std::size_t not_heard = 0, bad = 0;
  // The kept rows' positions and dataset rows, reused for every chunk.
  std::vector<double> positions;
  std::vector<std::int64_t> sources;
  progress_bar bar("features", "rows");
  // Each worker's reads and writes run beside the other workers' features.
  pipeline::stream_features(reader, extractor, threads,
                            [&](std::size_t first, const io::dataset_chunk& chunk,
                                pipeline::chunk_feature_extractor::rows& rows) {
    not_heard += rows.not_heard;
    bad += rows.bad;
    // Kept rows compacted in place (a row only moves towards the front).
    std::size_t w = 0;
    positions.clear();
    sources.clear();
    for (std::size_t i = 0; i < chunk.num_samples; ++i) {
      if (!rows.keep[i]) continue;
      if (w != i) {
        std::copy_n(rows.values.begin() + static_cast<std::ptrdiff_t>(i * row_features), row_features,
                    rows.values.begin() + static_cast<std::ptrdiff_t>(w * row_features));
      }
      positions.insert(positions.end(), chunk.positions.begin() + i * h.num_dims,
                       chunk.positions.begin() + (i + 1) * h.num_dims);
      sources.push_back(static_cast<std::int64_t>(first + i));
      ++w;
    }
    writer.append(w, std::span<const float>(rows.values).first(w * row_features), positions, sources);
    bar.update(first + chunk.num_samples, n);
  });
  bar.finish();
  if (writer.num_rows() == 0) {
    raise("'{}' has no rows with usable CSI: {} not heard by an AP (valid = 0), {} all-zero or non-finite", o.in,
          not_heard, bad);
  }
  writer.commit(not_heard + bad);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("read {} rows of '{}'; wrote {} rows x {} features ({}, delay {}, C = {}{}{}) to '{}' "
             "in {:.2f} s ({:.0f} rows/s)\n",
             n, o.in, writer.num_rows(), row_features, fh.type, fh.delay, fh.cp_length,
             config.per_tx ? ", per TX" : "", config.compact ? ", compact" : "", o.out, elapsed,
             static_cast<double>(n) / elapsed);
  if (not_heard + bad > 0) {
    fmt::print("dropped {} rows: {} not heard by an AP (valid = 0), {} all-zero or non-finite CSI\n",
               not_heard + bad, not_heard, bad);
  }
}

}  // namespace

void add_features_command(CLI::App& app) {
  auto o = std::make_shared<features_options>();
  auto* cmd = app.add_subcommand("features", "extract CSI features from a dataset");
  cmd->add_option("--in", o->in, "dataset file")->required();
  cmd->add_option("--out", o->out, "features file to write")->required();
  // --features/--type, --delay, --taps, --first-tap, --per-tx, --compact and --ap from the
  // field lists (features/feature_config.h, pipeline/feature_stream.h); a file holds every TX.
  cli_field_binder fields(*cmd, {"tx"});
  pipeline::visit_fields(fields, o->selection);
  cmd->add_option("--threads", o->threads, "worker threads (default: all cores)");
  cmd->callback([o] { run_features(*o); });
}

}  // namespace csipos::app
