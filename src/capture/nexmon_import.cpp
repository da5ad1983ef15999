// SPDX-License-Identifier: MIT
#include "csipos/capture/nexmon_import.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/pcap_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <map>
#include <memory>

namespace csipos::capture {

double wifi_channel_frequency_hz(int channel) {
  if (channel >= 1 && channel <= 13) return (2407.0 + 5.0 * channel) * 1e6;
  if (channel == 14) return 2484e6;
  return (5000.0 + 5.0 * channel) * 1e6;
}

namespace {

// A frame that passed the filters: its header and CSI words (valid while the packet is).
struct kept_frame {
  nexmon_header header;
  std::span<const std::uint8_t> words;
};

// Calls on_frame(time_s, kept_frame) for every packet that is a Nexmon frame passing the
// filters; counts the rest in `report` (when count is set: the first pass must not count).
template <typename OnFrame>
void for_each_frame(pcap_reader& pcap, const nexmon_import_options& o, import_report* report, OnFrame on_frame) {
  const int link = pcap.link_type();
  const auto drop = [&](std::string_view why) {
    if (report) report->drop(why);
  };
  const std::string other_port = fmt::format("not UDP port {}", o.udp_port);
  while (const auto packet = pcap.next()) {
    if (report) ++report->packets_read;
    const auto udp = udp_in_packet(link, packet->bytes);
    if (!udp) {
      drop("not IPv4/UDP");
      continue;
    }
    if (udp->destination_port != o.udp_port) {
      drop(other_port);
      continue;
    }
    const auto r = decode_nexmon_header(udp->payload, o.decode);
    if (!r.header) {
      drop(r.skip_reason);
      continue;
    }
    const auto& h = *r.header;
    if (o.source_mac && h.source_mac != *o.source_mac) {
      drop("other source MAC");
      continue;
    }
    if (o.channel && h.channel != *o.channel) {
      drop("other channel");
      continue;
    }
    if (o.bandwidth_hz && h.bandwidth_hz != *o.bandwidth_hz) {
      drop("other bandwidth");
      continue;
    }
    on_frame(packet->time_s, kept_frame{h, r.csi_words});
  }
  if (report && pcap.truncated()) report->drop("truncated record at the end of the capture");
}

// A group being filled: its row sits at the end of the capture's CSI (removed again when the
// group closes incomplete), so the CSI words are decoded straight into their final place.
struct open_group {
  std::uint16_t sequence = 0;
  std::size_t row = 0;
  std::uint32_t seen = 0;  // bit per (core, stream)
};

csi_capture import(const std::function<std::unique_ptr<pcap_reader>()>& open_capture, const std::string& name,
                   const nexmon_import_options& o) {
  csi_capture c;
  // Pass 1: headers only - the grid, MR and MT come from every kept frame.
  double bw = 0.0;
  int channel = 0, max_core = 0, max_stream = 0;
  std::size_t num_frames = 0;
  {
    auto pcap = open_capture();
    for_each_frame(*pcap, o, nullptr, [&](double, const kept_frame& f) {
      if (num_frames++ == 0) {
        bw = f.header.bandwidth_hz;
        channel = f.header.channel;
      } else if (f.header.bandwidth_hz != bw) {
        raise("'{}' mixes {:.0f} and {:.0f} MHz frames; choose one (the import's bandwidth_hz)", name, bw / 1e6,
              f.header.bandwidth_hz / 1e6);
      } else if (f.header.channel != channel) {  // one carrier per dataset: the other's would be mislabelled
        raise("'{}' mixes frames of channels {} and {}; choose one (the import's channel, --channel)", name, channel, f.header.channel);
      }
      max_core = std::max(max_core, f.header.core);
      max_stream = std::max(max_stream, f.header.stream);
    });
  }
  c.num_rx = o.num_rx > 0 ? o.num_rx : max_core + 1;
  c.num_tx = o.num_tx > 0 ? o.num_tx : max_stream + 1;
  if (c.num_rx * c.num_tx > 32) raise("'{}': {} x {} (core, stream) pairs; at most 32 are supported", name, c.num_rx, c.num_tx);
  c.numerology = num_frames > 0 ? vht_numerology(bw, wifi_channel_frequency_hz(channel)) : vht_numerology(20e6);
  const int w = c.numerology.num_subcarriers;
  if (o.phy_status_words) {
    // Raw FFT word k is subcarrier k for k < W/2: words 0..2 (or 28..30 at 20 MHz).
    const int first = w == 64 ? 28 : 0;
    std::erase_if(c.numerology.used_subcarriers, [&](int i) {
      const int s = subcarrier_number(i, w);
      return s >= first && s <= first + 2;
    });
  }
  const std::size_t mr = static_cast<std::size_t>(c.num_rx), mt = static_cast<std::size_t>(c.num_tx);
  const std::size_t row = static_cast<std::size_t>(w) * mr * mt;
  const std::uint32_t complete = (mr * mt == 32) ? 0xffffffffu : (1u << (mr * mt)) - 1u;
  // Tones to zero after decoding (untrained: DC, guards, PHY-status words).
  std::vector<std::size_t> untrained;
  {
    std::vector<std::uint8_t> trained(static_cast<std::size_t>(w), 0);
    for (const int i : c.numerology.used_subcarriers) trained[static_cast<std::size_t>(i)] = 1;
    for (std::size_t i = 0; i < trained.size(); ++i) {
      if (!trained[i]) untrained.push_back(i);
    }
  }
  // Pass 2: group and decode. A complete row takes MR x MT frames, which bounds the output.
  c.csi.reserve((num_frames / (mr * mt) + 1) * row);
  c.time_s.reserve(num_frames / (mr * mt) + 1);
  std::map<std::array<std::uint8_t, 6>, open_group> open;
  std::vector<std::uint8_t> row_done;    // per row of c.csi: complete and kept
  const auto close = [&](const open_group& g) {
    if (g.seen != complete) {
      c.report.drop("incomplete (core, stream) group");
      return;
    }
    row_done[g.row] = 1;
  };
  auto pcap = open_capture();
  for_each_frame(*pcap, o, &c.report, [&](double t, const kept_frame& f) {
    const auto& h = f.header;
    if (h.core >= c.num_rx || h.stream >= c.num_tx) {
      c.report.drop("core or stream beyond --rx/--tx");
      return;
    }
    const std::size_t slot = static_cast<std::size_t>(h.core) * mt + static_cast<std::size_t>(h.stream);
    auto it = open.find(h.source_mac);
    // A new sequence number starts a new frame; so does a (core, stream) the open group already
    // has - some firmware writes sequence 0 on every frame.
    if (it != open.end() && (it->second.sequence != h.sequence || (it->second.seen >> slot) & 1u)) {
      close(it->second);
      open.erase(it);
      it = open.end();
    }
    if (it == open.end()) {
      open_group g;
      g.sequence = h.sequence;
      g.row = c.time_s.size();
      c.time_s.push_back(t);
      c.csi.resize(c.csi.size() + row);
      row_done.push_back(0);
      it = open.emplace(h.source_mac, g).first;
    }
    auto& g = it->second;
    g.seen |= 1u << slot;
    // While a row is being filled it is slot-major, [MR * MT][W] (transposed below), so each
    // frame decodes into one contiguous run. fftshift on the way: raw words 0..W/2-1 are
    // subcarriers 0..W/2-1 (centred W/2..W-1), words W/2..W-1 the negative ones.
    cf32* out = c.csi.data() + g.row * row + slot * static_cast<std::size_t>(w);
    const std::size_t half = static_cast<std::size_t>(w / 2);
    decode_nexmon_words(f.words.first(4 * half), o.decode, {out + half, half});
    decode_nexmon_words(f.words.subspan(4 * half), o.decode, {out, half});
    for (const auto i : untrained) out[i] = cf32{};
  });
  for (const auto& [mac, g] : open) close(g);
  // Compact (drop the rows of incomplete groups; rows are in the order of their first frame)
  // and transpose each kept row from [MR * MT][W] to the dataset's [W][MR][MT].
  std::size_t kept = 0;
  std::vector<cf32> scratch(mr * mt > 1 ? row : 0);
  for (std::size_t r = 0; r < row_done.size(); ++r) {
    if (!row_done[r]) continue;
    cf32* src = c.csi.data() + r * row;
    cf32* dst = c.csi.data() + kept * row;
    if (mr * mt > 1) {
      for (std::size_t slot = 0; slot < mr * mt; ++slot) {
        for (std::size_t i = 0; i < static_cast<std::size_t>(w); ++i) scratch[i * mr * mt + slot] = src[slot * static_cast<std::size_t>(w) + i];
      }
      std::copy(scratch.begin(), scratch.end(), dst);
    } else if (kept != r) {
      std::copy_n(src, row, dst);
    }
    c.time_s[kept] = c.time_s[r];
    ++kept;
  }
  c.time_s.resize(kept);
  c.csi.resize(kept * row);
  c.report.rows_kept = kept;
  return c;
}

// Filters no frame can pass are a mistake, not a request for an empty capture.
void check_filters(const nexmon_import_options& o) {
  // An option that would do nothing: the other chips store packed floats, not int16 pairs.
  if (o.decode.q_before_i && o.decode.chip != nexmon_chip::bcm4339 && o.decode.chip != nexmon_chip::bcm43455c0) {
    raise("nexmon Q before I is the int16 order of 4339 and 43455c0 firmware; chip {} stores no int16 pairs", to_string(o.decode.chip));
  }
  if (o.channel && (*o.channel < 1 || *o.channel > 196)) raise("nexmon channel filter = {}; must be a Wi-Fi channel, 1..196", *o.channel);
  if (o.bandwidth_hz && *o.bandwidth_hz != 20e6 && *o.bandwidth_hz != 40e6 && *o.bandwidth_hz != 80e6 && *o.bandwidth_hz != 160e6) {
    raise("nexmon bandwidth filter = {:g} MHz; must be 20, 40, 80 or 160", *o.bandwidth_hz / 1e6);
  }
}

}  // namespace

csi_capture import_nexmon(const std::filesystem::path& path, const nexmon_import_options& options) {
  check_filters(options);
  // Both passes read from memory when the capture fits comfortably (one read of the file
  // instead of two small stdio reads per packet per pass: ~4x faster); huge captures stream.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size <= (std::uintmax_t{1} << 30)) {
    const auto bytes = io::read_file_bytes(path);
    const auto name = path.string();
    return import([&] { return std::make_unique<pcap_reader>(std::span<const std::uint8_t>(bytes), name); }, name, options);
  }
  return import([&] { return std::make_unique<pcap_reader>(path); }, path.string(), options);
}

csi_capture import_nexmon_bytes(std::span<const std::uint8_t> bytes, const nexmon_import_options& options) {
  check_filters(options);
  return import([&] { return std::make_unique<pcap_reader>(bytes, "capture in memory"); }, "capture in memory", options);
}

}  // namespace csipos::capture
