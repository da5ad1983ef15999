// SPDX-License-Identifier: MIT
// Packets of a pcap capture (libpcap; pcap and pcapng, micro- or nanosecond stamps) and the UDP
// payloads inside them. libpcap stays in src/.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace csipos::capture {

struct pcap_packet {
  /// Capture time [s] since the epoch (the record's time stamp).
  double time_s = 0.0;
  /// The captured bytes (valid until the next call to next()).
  std::span<const std::uint8_t> bytes;
};

class pcap_reader {
 public:
  /// Opens a capture file; throws csipos::error naming the file and libpcap's reason.
  explicit pcap_reader(const std::filesystem::path& path);
  /// Reads a capture held in memory (fuzzing, tests, benchmarks); `bytes` must outlive the
  /// reader. `name` appears in messages.
  pcap_reader(std::span<const std::uint8_t> bytes, std::string_view name);
  ~pcap_reader();
  pcap_reader(const pcap_reader&) = delete;
  pcap_reader& operator=(const pcap_reader&) = delete;

  /// The link-layer type (DLT_*): 1 Ethernet, 101 raw IP, 113 Linux cooked.
  int link_type() const;
  /// The next packet, or nullopt at the end. A capture cut mid-record ends the packets and
  /// sets truncated().
  std::optional<pcap_packet> next();
  bool truncated() const { return truncated_; }

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
  bool truncated_ = false;
};

struct udp_datagram {
  std::uint16_t source_port = 0, destination_port = 0;
  std::span<const std::uint8_t> payload;
};

/// The UDP datagram inside a captured packet of `link_type` (IPv4 only), bounded by the IP
/// total length and the UDP length (link-layer padding is ignored); nullopt when it is not a
/// complete, unfragmented IPv4/UDP packet.
std::optional<udp_datagram> udp_in_packet(int link_type, std::span<const std::uint8_t> bytes);

}  // namespace csipos::capture
