// SPDX-License-Identifier: MIT
#include "csipos/io/nexmon_import.h"

#include "csipos/core/error.h"
#include "csipos/io/pcap_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>

namespace csipos::io {

double wifi_channel_frequency_hz(int channel) {
  if (channel >= 1 && channel <= 13) return (2407.0 + 5.0 * channel) * 1e6;
  if (channel == 14) return 2484e6;
  return (5000.0 + 5.0 * channel) * 1e6;
}

namespace {

struct group {
  std::uint16_t sequence = 0;
  double time_s = 0.0;
  std::vector<cf32> csi;             // [W, MR, MT] centred
  std::vector<std::uint8_t> seen;    // [MR * MT]
};

struct decoded {
  double time_s;
  nexmon_frame frame;
};

// Every frame of the capture that passes the filters (the second pass needs MR, MT and the
// grid, which come from all of them).
std::vector<decoded> read_frames(pcap_reader& pcap, const nexmon_import_options& o, import_report& report) {
  std::vector<decoded> frames;
  const int link = pcap.link_type();
  while (const auto packet = pcap.next()) {
    ++report.packets_read;
    const auto udp = udp_in_packet(link, packet->bytes);
    if (!udp) {
      report.drop("not IPv4/UDP");
      continue;
    }
    if (udp->destination_port != o.udp_port) {
      report.drop(fmt::format("not UDP port {}", o.udp_port));
      continue;
    }
    auto r = decode_nexmon_payload(udp->payload, o.decode);
    if (!r.frame) {
      report.drop(std::string(r.skip_reason));
      continue;
    }
    const auto& h = r.frame->header;
    if (o.source_mac && h.source_mac != *o.source_mac) {
      report.drop("other source MAC");
      continue;
    }
    if (o.channel && h.channel != *o.channel) {
      report.drop("other channel");
      continue;
    }
    if (o.bandwidth_hz && h.bandwidth_hz != *o.bandwidth_hz) {
      report.drop("other bandwidth");
      continue;
    }
    frames.push_back({packet->time_s, std::move(*r.frame)});
  }
  if (pcap.truncated()) report.drop("truncated record at the end of the capture");
  return frames;
}

csi_capture import(pcap_reader& pcap, const std::string& name, const nexmon_import_options& o) {
  csi_capture c;
  auto frames = read_frames(pcap, o, c.report);
  if (frames.empty()) return c;  // an empty capture is reported, not an error here
  const double bw = frames[0].frame.header.bandwidth_hz;
  const int channel = frames[0].frame.header.channel;
  int max_core = 0, max_stream = 0;
  for (const auto& f : frames) {
    if (f.frame.header.bandwidth_hz != bw) {
      raise("'{}' mixes {:.0f} and {:.0f} MHz frames; choose one with --bandwidth-mhz", name, bw / 1e6,
            f.frame.header.bandwidth_hz / 1e6);
    }
    max_core = std::max(max_core, f.frame.header.core);
    max_stream = std::max(max_stream, f.frame.header.stream);
  }
  c.num_rx = o.num_rx > 0 ? o.num_rx : max_core + 1;
  c.num_tx = o.num_tx > 0 ? o.num_tx : max_stream + 1;
  c.numerology = vht_numerology(bw, wifi_channel_frequency_hz(channel));
  const int w = c.numerology.num_subcarriers;
  if (o.phy_status_words) {
    // Raw FFT word k is subcarrier k for k < W/2: words 0..2 (or 28..30 at 20 MHz).
    const int first = w == 64 ? 28 : 0;
    auto& used = c.numerology.used_subcarriers;
    std::erase_if(used, [&](int i) {
      const int s = subcarrier_number(i, w);
      return s >= first && s <= first + 2;
    });
  }
  std::vector<std::uint8_t> trained(static_cast<std::size_t>(w), 0);
  for (const int i : c.numerology.used_subcarriers) trained[static_cast<std::size_t>(i)] = 1;
  const std::size_t mr = static_cast<std::size_t>(c.num_rx), mt = static_cast<std::size_t>(c.num_tx);
  std::map<std::array<std::uint8_t, 6>, group> open;
  const auto close = [&](group& g) {
    if (std::find(g.seen.begin(), g.seen.end(), std::uint8_t{0}) != g.seen.end()) {
      c.report.drop("incomplete (core, stream) group");
      return;
    }
    c.time_s.push_back(g.time_s);
    c.csi.insert(c.csi.end(), g.csi.begin(), g.csi.end());
    ++c.report.rows_kept;
  };
  for (const auto& f : frames) {
    const auto& h = f.frame.header;
    if (h.core >= c.num_rx || h.stream >= c.num_tx) {
      c.report.drop("core or stream beyond --rx/--tx");
      continue;
    }
    const std::size_t slot = static_cast<std::size_t>(h.core) * mt + static_cast<std::size_t>(h.stream);
    auto it = open.find(h.source_mac);
    // A new sequence number starts a new frame; so does a (core, stream) the open group already
    // has - some firmware writes sequence 0 on every frame.
    if (it != open.end() && (it->second.sequence != h.sequence || it->second.seen[slot])) {
      close(it->second);
      open.erase(it);
      it = open.end();
    }
    if (it == open.end()) {
      group g;
      g.sequence = h.sequence;
      g.time_s = f.time_s;
      g.csi.assign(static_cast<std::size_t>(w) * mr * mt, cf32{});
      g.seen.assign(mr * mt, 0);
      it = open.emplace(h.source_mac, std::move(g)).first;
    }
    auto& g = it->second;
    g.seen[slot] = 1;
    for (int k = 0; k < w; ++k) {
      const int centred = (k + w / 2) % w;  // fftshift
      if (trained[static_cast<std::size_t>(centred)]) {
        g.csi[(static_cast<std::size_t>(centred) * mr + static_cast<std::size_t>(h.core)) * mt + static_cast<std::size_t>(h.stream)] =
            f.frame.csi[static_cast<std::size_t>(k)];
      }
    }
  }
  for (auto& [mac, g] : open) close(g);
  // Rows come out per transmitter in closing order; keep them in time order.
  std::vector<std::size_t> order(c.time_s.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.time_s[a] < c.time_s[b]; });
  csi_capture sorted = c;
  const std::size_t row = c.row_size();
  for (std::size_t i = 0; i < order.size(); ++i) {
    sorted.time_s[i] = c.time_s[order[i]];
    std::copy_n(c.csi.begin() + static_cast<std::ptrdiff_t>(order[i] * row), row,
                sorted.csi.begin() + static_cast<std::ptrdiff_t>(i * row));
  }
  return sorted;
}

}  // namespace

csi_capture import_nexmon(const std::filesystem::path& path, const nexmon_import_options& options) {
  pcap_reader pcap(path);
  return import(pcap, path.string(), options);
}

csi_capture import_nexmon_bytes(std::span<const std::uint8_t> bytes, const nexmon_import_options& options) {
  pcap_reader pcap(bytes, "capture in memory");
  return import(pcap, "capture in memory", options);
}

}  // namespace csipos::io
