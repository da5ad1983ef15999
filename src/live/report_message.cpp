// SPDX-License-Identifier: MIT
#include "csipos/live/report_message.h"

#include "csipos/core/covariance_check.h"
#include "csipos/core/error.h"
#include "csipos/core/fnv1a.h"
#include "csipos/core/probability_map_check.h"
#include "csipos/core/units.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace csipos::live {
namespace {

constexpr std::uint8_t magic[3] = {'C', 'S', 'R'};
constexpr std::size_t max_tx = 8, max_cells = 65536;
// The TX byte of a network of every TX antenna.
constexpr std::uint8_t every_tx = 255;
constexpr std::uint16_t maps_flag = 1, calibrated_flag = 2, known_flags = maps_flag | calibrated_flag;


// The checks shared by the encoder (throws) and the decoder (counts): empty when valid.
std::string_view invalid(const device_report& r) {
  if (!valid_name(r.site)) return "invalid site name";
  if (!valid_name(r.ap)) return "invalid AP name";
  if (!valid_name(r.device)) return "invalid device name";
  if (r.dims != 2 && r.dims != 3) return "dims not 2 or 3";
  if (r.tx.empty() || r.tx.size() > max_tx) return "TX count not 1..8";
  if (!std::isfinite(r.time_s) || r.time_s < 0.0) return "time not finite and >= 0";
  if (r.sequence > 4095) return "sequence beyond 4095";
  const std::size_t d = static_cast<std::size_t>(r.dims);
  const std::size_t cells = r.tx.front().map.size();
  std::uint32_t seen = 0;
  for (const auto& t : r.tx) {
    if (t.tx && (*t.tx < 0 || *t.tx >= static_cast<int>(max_tx))) return "TX index not 0..7";
    const int bit = t.tx.value_or(static_cast<int>(max_tx));  // every TX antenna: the bit after TX 7
    if ((seen >> bit) & 1u) return "TX index repeated";
    seen |= 1u << bit;
    if (t.mean.size() != d || t.covariance.size() != d * d) return "moment sizes do not match dims";
    for (const double v : t.mean)
      if (!std::isfinite(v)) return "mean not finite";
    for (const double v : t.mean)
      if (std::abs(v) > max_position_m) return "mean beyond 1e7 m";
    for (const double v : t.covariance)
      if (!std::isfinite(v)) return "covariance not finite";
    for (std::size_t i = 0; i < d; ++i)
      if (t.covariance[i * d + i] > max_position_m * max_position_m) return "variance beyond (1e7 m)^2";
    for (std::size_t i = 0; i < d; ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (t.covariance[i * d + j] != t.covariance[j * d + i]) return "covariance not symmetric";
    if (!positive_semidefinite(t.covariance, r.dims, moment_rounding_m2(t.mean))) return "covariance not positive semi-definite";
    if (t.map.size() != cells) return "maps of different sizes";
    if (!t.map.empty()) {
      if (cells > max_cells) return "map larger than 65536 cells";
      switch (probability_map_problem(t.map).what) {
        case map_problem::kind::bad_entry: return "map entry not finite and >= 0";
        case map_problem::kind::bad_sum: return "map does not sum to 1";
        case map_problem::kind::none: break;
      }
    }
  }
  return {};
}

class writer {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  }
  template <typename T>
  void le(T v) {  // little-endian hosts only (x86, ARM), as the rest of csipos's formats
    static_assert(std::endian::native == std::endian::little);
    bytes(&v, sizeof v);
  }
  void name(const std::string& s) {
    le(static_cast<std::uint8_t>(s.size()));
    bytes(s.data(), s.size());
  }
  std::vector<std::uint8_t> out;
};

class reader {
 public:
  explicit reader(std::span<const std::uint8_t> b) : b_(b) {}
  template <typename T>
  bool le(T& v) {
    if (b_.size() - at_ < sizeof v) return false;
    std::memcpy(&v, b_.data() + at_, sizeof v);
    at_ += sizeof v;
    return true;
  }
  bool name(std::string& s) {
    std::uint8_t n = 0;
    if (!le(n) || b_.size() - at_ < n) return false;
    s.assign(reinterpret_cast<const char*>(b_.data() + at_), n);
    at_ += n;
    return true;
  }
  std::size_t left() const { return b_.size() - at_; }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
};

}  // namespace

std::vector<std::uint8_t> encode_report(const device_report& r) {
  if (const auto why = invalid(r); !why.empty()) raise("report of device '{}' from AP '{}': {}", r.device, r.ap, why);
  writer w;
  w.bytes(magic, 3);
  w.le(report_version);
  w.le(static_cast<std::uint8_t>(r.dims));
  w.le(static_cast<std::uint8_t>(r.tx.size()));
  const bool maps = !r.tx.front().map.empty();
  w.le(static_cast<std::uint16_t>((maps ? maps_flag : 0) | (r.calibrated ? calibrated_flag : 0)));
  w.le(r.time_s);
  w.le(r.sequence);
  w.le(r.model_id);
  w.le(r.grid_id);
  w.name(r.site), w.name(r.ap), w.name(r.device);
  const std::size_t d = static_cast<std::size_t>(r.dims);
  for (const auto& t : r.tx) {
    w.le(t.tx ? static_cast<std::uint8_t>(*t.tx) : every_tx);
    for (const double v : t.mean) w.le(v);
    for (std::size_t i = 0; i < d; ++i)
      for (std::size_t j = i; j < d; ++j) w.le(t.covariance[i * d + j]);
  }
  if (maps) {
    w.le(static_cast<std::uint32_t>(r.tx.front().map.size()));
    for (const auto& t : r.tx) w.bytes(t.map.data(), t.map.size() * sizeof(float));
  }
  return std::move(w.out);
}

report_decode_result decode_report(std::span<const std::uint8_t> payload) {
  report_decode_result res;
  const auto reject = [&](std::string_view why) {
    res.reject_reason = why;
    return res;
  };
  if (payload.size() > max_report_bytes) return reject("oversized");
  if (payload.size() < 4 || std::memcmp(payload.data(), magic, 3) != 0) return reject("not a csipos report");
  const std::uint8_t version = payload[3];
  if (version != 1 && version != report_version) return reject("unsupported version");
  reader in(payload.subspan(4));
  device_report r;
  std::uint8_t dims = 0, num_tx = 0;
  std::uint16_t flags = 0;
  if (!in.le(dims) || !in.le(num_tx) || !in.le(flags) || !in.le(r.time_s) || !in.le(r.sequence) || !in.le(r.model_id) ||
      (version >= 2 && !in.le(r.grid_id)))
    return reject("truncated");
  if (flags & ~known_flags) return reject("unknown flags");
  r.calibrated = (flags & calibrated_flag) != 0;
  if (dims != 2 && dims != 3) return reject("dims not 2 or 3");
  if (num_tx == 0 || num_tx > max_tx) return reject("TX count not 1..8");
  if (!in.name(r.site) || !in.name(r.ap) || !in.name(r.device)) return reject("truncated");
  r.dims = dims;
  const std::size_t d = dims;
  r.tx.resize(num_tx);
  for (auto& t : r.tx) {
    std::uint8_t tx = 0;
    if (!in.le(tx)) return reject("truncated");
    t.tx = tx == every_tx ? std::nullopt : std::optional<int>(tx);
    t.mean.resize(d);
    t.covariance.resize(d * d);
    for (auto& v : t.mean)
      if (!in.le(v)) return reject("truncated");
    for (std::size_t i = 0; i < d; ++i) {
      for (std::size_t j = i; j < d; ++j) {
        if (!in.le(t.covariance[i * d + j])) return reject("truncated");
        t.covariance[j * d + i] = t.covariance[i * d + j];
      }
    }
  }
  if (flags & maps_flag) {
    std::uint32_t cells = 0;
    if (!in.le(cells)) return reject("truncated");
    if (cells == 0 || cells > max_cells) return reject("map size not 1..65536");
    if (in.left() < static_cast<std::size_t>(cells) * num_tx * sizeof(float)) return reject("truncated");
    for (auto& t : r.tx) {
      t.map.resize(cells);
      for (auto& p : t.map) in.le(p);
    }
  }
  if (in.left() != 0) return reject("trailing bytes");
  if (const auto why = invalid(r); !why.empty()) return reject(why);
  res.report = std::move(r);
  return res;
}

std::string report_topic(std::string_view site, std::string_view ap, std::string_view device) {
  for (const auto& [what, n] : {std::pair{"site", site}, {"AP", ap}, {"device", device}}) {
    if (!valid_name(n)) raise("report topic: {} name '{}' is not 1..64 printable characters without '/', '+', '#'", what, n);
  }
  return fmt::format("csipos/v1/{}/reports/{}/{}", site, ap, device);
}

std::optional<report_topic_parts> parse_report_topic(std::string_view topic) {
  std::vector<std::string_view> level;
  for (std::size_t at = 0;;) {
    const auto slash = topic.find('/', at);
    level.push_back(topic.substr(at, slash == std::string_view::npos ? std::string_view::npos : slash - at));
    if (slash == std::string_view::npos) break;
    at = slash + 1;
  }
  if (level.size() != 6 || level[0] != "csipos" || level[1] != "v1" || level[3] != "reports") return std::nullopt;
  if (!valid_name(level[2]) || !valid_name(level[4]) || !valid_name(level[5])) return std::nullopt;
  return report_topic_parts{std::string(level[2]), std::string(level[4]), std::string(level[5])};
}

report_decode_result decode_report_on_topic(std::string_view topic, std::span<const std::uint8_t> payload) {
  report_decode_result res;
  const auto parts = parse_report_topic(topic);
  if (!parts) {
    res.reject_reason = "not a report topic";
    return res;
  }
  res = decode_report(payload);
  if (!res.report) return res;
  std::string_view why;
  if (res.report->site != parts->site) why = "site differs from the topic's";
  else if (res.report->ap != parts->ap) why = "AP differs from the topic's";
  else if (res.report->device != parts->device) why = "device differs from the topic's";
  if (!why.empty()) {
    res.report.reset();
    res.reject_reason = why;
  }
  return res;
}

std::uint32_t device_partition(std::string_view device, std::uint32_t parts) {
  return parts == 0 ? 0 : static_cast<std::uint32_t>(fnv1a(device) % parts);
}

}  // namespace csipos::live
