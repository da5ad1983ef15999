// SPDX-License-Identifier: MIT
#include "provenance.h"

#include "csipos/core/error.h"

namespace csipos::app {

void check_same_source(const io::prediction_file& p, const std::string& pred_path, const io::dataset_reader& data,
                       bool allow_mismatch) {
  if (allow_mismatch || p.source_fingerprint.empty()) return;  // files from before fingerprints: nothing to compare
  const auto fingerprint = io::dataset_fingerprint(data, p.fingerprint_version);  // as the file computed it
  if (p.source_fingerprint != fingerprint) {
    raise("'{}' was predicted on '{}' ({}), not on '{}' ({}); --allow-mismatch if you mean it", pred_path, p.source,
          p.source_fingerprint, data.path().string(), fingerprint);
  }
}

// Maps of different test sets share row numbers, not rows: every file (ensemble members
// included) must come from the dataset of the first one that records its source.
void check_one_source(const std::vector<io::prediction_file>& files, const std::vector<std::string>& paths) {
  std::size_t first = files.size();
  for (std::size_t b = 0; b < files.size(); ++b) {
    if (files[b].source_fingerprint.empty()) continue;
    if (first == files.size()) {
      first = b;
    } else if (files[b].fingerprint_version == files[first].fingerprint_version &&
               files[b].source_fingerprint != files[first].source_fingerprint) {
      // Fingerprints of two versions cannot be compared without the dataset; such a pair passes.
      raise("'{}' was predicted on '{}', '{}' on '{}' (different data); --allow-mismatch if you mean it", paths[b],
            files[b].source, paths[first], files[first].source);
    }
  }
}

}  // namespace csipos::app
