// SPDX-License-Identifier: MIT
#include "csipos/capture/nexmon_grouper.h"

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <bit>

namespace csipos::capture {

nexmon_grouper::nexmon_grouper(const ofdm_numerology& numerology, int num_rx, int num_tx, const nexmon_options& decode)
    : numerology_(numerology), num_rx_(num_rx), num_tx_(num_tx), decode_(decode) {
  if (num_rx < 1 || num_tx < 1 || num_rx * num_tx > 32) {
    raise("nexmon_grouper: {} x {} (core, stream) pairs; must be 1..32", num_rx, num_tx);
  }
  complete_ = num_rx * num_tx == 32 ? 0xffffffffu : (1u << (num_rx * num_tx)) - 1u;
  trained_.assign(static_cast<std::size_t>(numerology.num_subcarriers), 0);
  for (const int i : numerology.used_subcarriers) trained_[static_cast<std::size_t>(i)] = 1;
  words_.resize(static_cast<std::size_t>(numerology.num_subcarriers));
  beyond_reason_ = fmt::format("core or stream beyond the {} x {} (core, stream) pairs expected", num_rx, num_tx);
  for (int seen = 0; seen <= num_rx * num_tx; ++seen) {
    incomplete_reasons_.push_back(fmt::format("incomplete (core, stream) group ({} of {} x {} pairs)", seen, num_rx, num_tx));
  }
}

std::optional<nexmon_row> nexmon_grouper::add(std::span<const std::uint8_t> payload, double time_s) {
  ++report_.packets_read;
  const auto r = decode_nexmon_header(payload, decode_);
  if (!r.header) {
    report_.drop(r.skip_reason);
    return std::nullopt;
  }
  const auto& h = *r.header;
  const std::size_t w = words_.size();
  if (r.csi_words.size() != 4 * w) {
    report_.drop("other bandwidth");
    return std::nullopt;
  }
  if (h.core >= num_rx_ || h.stream >= num_tx_) {
    report_.drop(beyond_reason_);
    return std::nullopt;
  }
  const auto mr = static_cast<std::size_t>(num_rx_), mt = static_cast<std::size_t>(num_tx_);
  const std::size_t slot = static_cast<std::size_t>(h.core) * mt + static_cast<std::size_t>(h.stream);
  auto it = open_.find(h.source_mac);
  // As the importer: a new sequence number, or a pair the open packet already has, starts a new one.
  if (it != open_.end() && (it->second.row.sequence != h.sequence || (it->second.seen >> slot) & 1u)) {
    drop_incomplete(it->second.seen);
    open_.erase(it);
    it = open_.end();
  }
  if (it == open_.end()) {
    open_row o;
    o.row.source_mac = h.source_mac;
    o.row.sequence = h.sequence;
    o.row.time_s = time_s;
    o.row.csi.assign(w * mr * mt, cf32{});
    it = open_.emplace(h.source_mac, std::move(o)).first;
  }
  auto& o = it->second;
  o.seen |= 1u << slot;
  decode_nexmon_words(r.csi_words, decode_, words_);
  // fftshift: raw word k is subcarrier k for k < W/2 (centred W/2 + k), k - W for the rest.
  for (std::size_t k = 0; k < w; ++k) {
    const std::size_t centred = (k + w / 2) % w;
    if (trained_[centred]) o.row.csi[centred * mr * mt + slot] = words_[k];
  }
  if (o.seen != complete_) return std::nullopt;
  auto row = std::move(o.row);
  open_.erase(it);
  ++report_.rows_kept;
  return row;
}

// How many pairs the packet had: frames of fewer streams (or cores) than the networks take
// leave every packet short by the same count, which says why.
void nexmon_grouper::drop_incomplete(std::uint32_t seen) {
  report_.drop(incomplete_reasons_[static_cast<std::size_t>(std::popcount(seen))]);
}

void nexmon_grouper::expire(double now_s, double max_age_s) {
  for (auto it = open_.begin(); it != open_.end();) {
    if (now_s - it->second.row.time_s > max_age_s) {
      drop_incomplete(it->second.seen);
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace csipos::capture
