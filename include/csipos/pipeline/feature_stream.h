// SPDX-License-Identifier: MIT
// Dataset rows -> CSI features, streamed chunk by chunk: which receivers a model reads (one AP,
// one TX antenna, or every (AP, TX) stacked) and the feature rows of those receivers for every
// packet they all heard. Torch-free: `csipos features`, training, prediction and the deployed
// locator all read through it.
#pragma once

#include "csipos/core/receiver_id.h"
#include "csipos/features/extractor.h"
#include "csipos/features/feature_config.h"
#include "csipos/io/dataset.h"

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::pipeline {

/// The receivers a model reads and the features it computes from them.
struct feature_selection {
  features::feature_config features;
  /// One AP's features, by its name (core/receiver_id.h), or (empty) every AP's stacked in the
  /// dataset's order ("1 NN, stacked features"). `--ap 1` (an index) is accepted and trained
  /// models store the name (named_selection).
  std::optional<std::string> ap = "0";
  /// One TX antenna m's own normalised vector f_m, or (empty) every TX antenna of the AP.
  std::optional<int> tx;

  bool stacked() const { return !ap.has_value(); }
  /// The receiver a one-AP selection reads; nullopt when stacked.
  std::optional<receiver_id> receiver() const {
    return ap ? std::optional<receiver_id>(receiver_id{.ap = *ap, .tx = tx}) : std::nullopt;
  }

  bool operator==(const feature_selection&) const = default;
};

/// The field list of feature_selection (core/fields.h): the features section, then "ap" and
/// "tx" (null, and "all" on the command line, for every one).
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, feature_selection>
void visit_fields(Visitor& v, Config& c) {
  v.section("features", c.features);
  v.field("ap", c.ap, {.flag = "--ap", .help = "the AP's name (or its index in the dataset), or 'all' for stacked features of every AP", .none = "all"});
  v.field("tx", c.tx,
          {.flag = "--tx", .help = "TX antenna index (its own feature vector), or 'all'", .min = 0, .none = "all"});
}

/// The dataset's AP indices a selection reads, in the order their features are concatenated:
/// the named AP (io::ap_index), or every AP when stacked. Throws naming `file`.
std::vector<std::size_t> selected_aps(const feature_selection& selection, const io::dataset_header& header,
                                      const std::string& file);
/// The AP whose shape (antennas) a model is built for: the chosen one, the first when stacked.
std::size_t first_ap(const feature_selection& selection, const io::dataset_header& header, const std::string& file);
/// `selection` with its AP named by the dataset's name for it (an index given as `--ap 1`
/// becomes "AP2"): what a trained model stores.
feature_selection named_selection(feature_selection selection, const io::dataset_header& header, const std::string& file);

/// The feature configuration the extractors run with: a single TX antenna and stacked (AP, TX)
/// vectors are normalised per TX antenna (docs/features.md, "Feature vector").
features::feature_config extractor_config(const feature_selection& selection);

/// Feature rows of dataset chunks for a selection: one extractor per chosen AP, each AP's vector
/// (or TX antenna `tx`'s own vector) concatenated in AP order. A row is kept only when every
/// chosen AP heard the packet (valid flag) and gave valid features. `header` must outlive it.
class chunk_feature_extractor {
 public:
  /// Throws csipos::error naming `file` when the selection's AP or TX antenna does not exist in
  /// `header` or the features cannot be computed on its OFDM grid.
  chunk_feature_extractor(const io::dataset_header& header, const std::string& file,
                          const feature_selection& selection, int threads);
  ~chunk_feature_extractor();

  std::size_t num_features() const { return num_features_; }
  /// The dataset's AP indices read, in the order their features are concatenated.
  const std::vector<std::size_t>& aps() const { return aps_; }
  /// Reals per TX antenna of the k-th chosen AP.
  std::size_t features_per_tx(std::size_t k) const;

  struct rows {
    std::vector<float> values;        // [n, num_features()]
    std::vector<std::uint8_t> keep;   // [n]
    /// Rows of this chunk dropped because an AP did not hear them / for invalid features.
    std::size_t not_heard = 0, bad = 0;
    /// One AP's features and validity before the concatenation; kept to be reused.
    std::vector<float> per_ap;
    std::vector<std::uint8_t> per_ap_valid;
  };
  /// Features of every row of `chunk` into `out` (its buffers are reused across calls).
  void extract(const io::dataset_chunk& chunk, rows& out) const;

 private:
  const io::dataset_header* header_;
  std::vector<std::size_t> aps_;
  std::optional<int> tx_;
  std::size_t num_features_ = 0;
  std::vector<std::unique_ptr<features::feature_extractor>> extractors_;
};

/// Features of a dataset for a selection: rows whose features are invalid (zero or non-finite
/// CSI, or an AP that did not hear the packet) are dropped and counted.
struct feature_matrix {
  std::size_t num_rows = 0, num_features = 0, num_dropped = 0;
  std::vector<float> values;          // [N, F]
  std::vector<double> positions;      // [N, D]
  std::vector<std::int64_t> rows;     // dataset row of each feature row
};

/// Rows read from the dataset per step by the streaming readers: 128 rows of a 4 x 2 AP are 2 MB
/// of CSI and 2 MB of features. 1024 rows spent a fifth of `csipos features` on page faults;
/// with the chunks shared out to workers (stream_features), 128 rows ran 3-5 % faster than 256,
/// their shorter last chunks leaving a worker idle less (docs/features.md).
inline constexpr std::size_t chunk_rows = 128;

/// What stream_features hands over for each chunk, in row order: the chunk read from the
/// dataset (its first row `first`) and its feature rows, which the consumer may change in place.
using chunk_consumer =
    std::function<void(std::size_t first, const io::dataset_chunk& chunk, chunk_feature_extractor::rows& rows)>;

/// Streams every row of `reader` through `x`, chunk_rows at a time, and calls `consume` once per
/// chunk in row order. `threads` workers each read a chunk, extract it (with `x`'s own threads:
/// build `x` with one) and consume every finished chunk whose turn has come, then take the next,
/// so the file's reads and whatever `consume` writes run beside the other workers' extraction
/// (`csipos features`, docs/features.md). HDF5 calls and `consume` take one lock: `consume` never
/// runs twice at once or beside a read's HDF5 calls, so it may write an HDF5 file or even read
/// `reader`; the CSI's bytes are copied outside it (dataset_reader::read_into). An error from reading, extracting or consuming stops every worker
/// and reaches the caller once they have all stopped (the first one raised).
void stream_features(const io::dataset_reader& reader, const chunk_feature_extractor& x, int threads,
                     const chunk_consumer& consume);

/// Extracts the selection's features from every row of `reader`, streaming it in chunks.
feature_matrix extract_features(const io::dataset_reader& reader, const feature_selection& selection, int threads);

}  // namespace csipos::pipeline
