// SPDX-License-Identifier: MIT
// One receiver as the whole system names it: an AP by its name and one of its TX antennas, or
// all of them. The dataset header, a model's input, a predictions file, NN fusion's weights, an
// agent's reports and the fusion service's slots all name a map by it; an AP's index exists only
// in a dataset's layout (/ap/<b>) and is looked up from the name in one place
// (io::ap_index, io/dataset.h).
#pragma once

#include <compare>
#include <optional>
#include <string>

namespace csipos {

struct receiver_id {
  /// The AP's name: the dataset header's (/ap/<b> attribute name), which is also the name an
  /// agent publishes under (--ap).
  std::string ap;
  /// One TX antenna (0-based, as --tx), or nullopt: a network of every TX antenna of the AP.
  std::optional<int> tx;

  friend bool operator==(const receiver_id&, const receiver_id&) = default;
  friend auto operator<=>(const receiver_id&, const receiver_id&) = default;
};

/// A TX antenna as messages and --tx name it: "0", or "all" for every TX antenna.
std::string tx_name(const std::optional<int>& tx);
/// "AP 'AP1', TX 0" or "AP 'AP1', TX all": how every message and table row names a receiver.
std::string label(const receiver_id& r);

}  // namespace csipos
