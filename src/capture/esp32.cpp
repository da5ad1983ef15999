// SPDX-License-Identifier: MIT
#include "csipos/capture/esp32.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/wrapping_clock.h"
#include "csipos/capture/nexmon_import.h"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <vector>

namespace csipos::capture {

esp32_ltf esp32_ltf_from_string(const std::string& name) {
  if (name == "lltf") return esp32_ltf::lltf;
  if (name == "htltf") return esp32_ltf::htltf;
  raise("unknown ESP32 training field '{}'; must be lltf or htltf", name);
}

namespace {

// Splits a CSV line on commas outside double quotes and square brackets.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  bool quoted = false;
  int depth = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"') quoted = !quoted;
    else if (c == '[') ++depth;
    else if (c == ']') depth = std::max(0, depth - 1);
    else if (c == ',' && !quoted && depth == 0) {
      out.push_back(line.substr(start, i - start));
      start = i + 1;
    }
  }
  out.push_back(line.substr(start));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (std::isspace(static_cast<unsigned char>(s.front())) || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (std::isspace(static_cast<unsigned char>(s.back())) || s.back() == '"')) s.remove_suffix(1);
  return s;
}

template <typename T>
bool parse_number(std::string_view s, T& v) {
  s = trim(s);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// "[1 -2 3 ...]" -> integers; false if anything else is in it or it is absurdly long.
bool parse_values(std::string_view s, std::vector<int>& out) {
  s = trim(s);
  if (s.size() < 2 || s.front() != '[' || s.back() != ']') return false;
  s = s.substr(1, s.size() - 2);
  out.clear();
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == ',')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != ',') ++j;
    int v = 0;
    if (!parse_number(s.substr(i, j - i), v) || v < -128 || v > 255 || out.size() >= 1024) return false;
    out.push_back(v);
    i = j;
  }
  return true;
}

const std::vector<std::string> default_columns{
    "type", "role", "mac", "rssi", "rate", "sig_mode", "mcs", "bandwidth", "smoothing", "not_sounding",
    "aggregation", "stbc", "fec_coding", "sgi", "noise_floor", "ampdu_cnt", "channel", "secondary_channel",
    "local_timestamp", "ant", "sig_len", "rx_state", "real_time_set", "real_timestamp", "len", "CSI_DATA"};

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

csi_capture import_esp32_text(std::string_view text, const esp32_import_options& o) {
  csi_capture c;
  c.num_rx = c.num_tx = 1;
  const int w = 64;
  c.numerology.num_subcarriers = w;
  c.numerology.bandwidth_hz = 20e6;
  c.numerology.subcarrier_spacing_hz = 312.5e3;
  c.numerology.cp_length = 16;
  const int edge = o.ltf == esp32_ltf::lltf ? 26 : 28;
  for (int s = -edge; s <= edge; ++s) {
    if (s != 0) c.numerology.used_subcarriers.push_back(subcarrier_index(s, w));
  }
  std::vector<std::string> columns = default_columns;
  const auto column = [&](const char* name) -> std::size_t {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? columns.size() : static_cast<std::size_t>(it - columns.begin());
  };
  std::vector<int> values;
  int channel = 0;
  wrapping_clock local_clock;  // local_timestamp [us]
  const std::string want_mac = lower(o.source_mac);
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    const auto f = split_fields(line);
    if (trim(f[0]) == "type") {  // a header line: use its column names
      columns.clear();
      for (const auto& name : f) columns.emplace_back(trim(name));
      continue;
    }
    ++c.report.packets_read;
    if (trim(f[0]) != "CSI_DATA") {
      c.report.drop("not a CSI_DATA line");
      continue;
    }
    const std::size_t i_mac = column("mac"), i_sig = column("sig_mode"), i_sec = column("secondary_channel"),
                      i_ts = column("local_timestamp"), i_len = column("len"), i_data = column("CSI_DATA"),
                      i_ch = column("channel");
    if (f.size() != columns.size() || i_data >= f.size() || i_ts >= f.size() || i_sig >= f.size()) {
      c.report.drop("wrong number of fields");
      continue;
    }
    if (!want_mac.empty() && lower(trim(f[i_mac])) != want_mac) {
      c.report.drop("other source MAC");
      continue;
    }
    int sig_mode = 0, secondary = 0, len = 0;
    std::uint32_t ts = 0;
    if (!parse_number(f[i_sig], sig_mode) || !parse_number(f[i_ts], ts) ||
        (i_sec < f.size() && !parse_number(f[i_sec], secondary)) || (i_len < f.size() && !parse_number(f[i_len], len)) ||
        !parse_values(f[i_data], values)) {
      c.report.drop("malformed field");
      continue;
    }
    // `len` is the firmware's buffer length; the tool may print fewer values than that (real
    // logs print the L-LTF's 128 of a 384-byte buffer), never more.
    if (i_len < f.size() && (len < 0 || values.size() > static_cast<std::size_t>(len))) {
      c.report.drop("more CSI values than len");
      continue;
    }
    if (values.size() % 2 != 0) {  // a line cut or garbled mid-pair (real 100 Hz logs have them)
      c.report.drop("odd number of CSI values");
      continue;
    }
    if (secondary != 0) {
      c.report.drop("HT40 layout (secondary channel) not supported");
      continue;
    }
    const std::size_t need = o.ltf == esp32_ltf::lltf ? 128 : 256;
    if (o.ltf == esp32_ltf::htltf && sig_mode != 1) {
      c.report.drop("no HT-LTF (non-HT frame)");
      continue;
    }
    if (values.size() < need) {
      c.report.drop("CSI shorter than the training field");
      continue;
    }
    // One carrier per dataset: the first frame's channel; frames of another are counted, not mislabelled.
    if (int ch = 0; i_ch < f.size() && parse_number(f[i_ch], ch) && ch > 0) {
      if (channel == 0) {
        channel = ch;
      } else if (ch != channel) {
        c.report.drop("another channel than the first frame's");
        continue;
      }
    }
    const std::size_t base = o.ltf == esp32_ltf::lltf ? 0 : 128;
    const std::size_t row0 = c.csi.size();
    c.csi.resize(row0 + static_cast<std::size_t>(w));
    for (const int i : c.numerology.used_subcarriers) {
      // Buffer order 0..31, -32..-1: buffer entry k is subcarrier k (k < 32) or k - 64.
      const int s = subcarrier_number(i, w);
      const auto k = static_cast<std::size_t>(s >= 0 ? s : s + 64);
      const auto im = static_cast<std::int8_t>(values[base + 2 * k]);
      const auto re = static_cast<std::int8_t>(values[base + 2 * k + 1]);
      c.csi[row0 + static_cast<std::size_t>(i)] = cf32(static_cast<float>(re), static_cast<float>(im));
    }
    c.time_s.push_back(1e-6 * local_clock.next(ts));
    ++c.report.rows_kept;
  }
  c.numerology.carrier_hz = wifi_channel_frequency_hz(channel > 0 ? channel : 6);
  return c;
}

csi_capture import_esp32(const std::filesystem::path& path, const esp32_import_options& options) {
  const auto bytes = io::read_file_bytes(path);
  return import_esp32_text(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), options);
}

}  // namespace csipos::capture
