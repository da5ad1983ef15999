// SPDX-License-Identifier: MIT
#include "csipos/capture/pcap_reader.h"

#include "csipos/core/error.h"

#include <dlfcn.h>
#include <pcap/pcap.h>

#include <cstdio>
#include <cstring>
#include <string>

namespace csipos::capture {
namespace {

// libpcap, opened by the first capture read through it: linking it would make every process of
// the capture floor map it and the 8 libraries it brings (libdbus, libsystemd, libgcrypt, ...),
// the AP agent's included, which reads a capture only with --replay (docs/architecture.md).
struct libpcap {
  decltype(&pcap_open_offline_with_tstamp_precision) open_offline;
  decltype(&pcap_fopen_offline_with_tstamp_precision) fopen_offline;
  decltype(&pcap_close) close;
  decltype(&pcap_datalink) datalink;
  decltype(&pcap_next_ex) next_ex;
};

const libpcap& pcap() {
  static const libpcap functions = [] {
    // Debian's soname first (the one built against), then other distributions'.
    void* library = nullptr;
    for (const char* name : {CSIPOS_PCAP_SONAME, "libpcap.so.1", "libpcap.so"}) {
      if ((library = ::dlopen(name, RTLD_NOW | RTLD_LOCAL)) != nullptr) break;
    }
    if (library == nullptr) {
      const char* why = ::dlerror();
      raise("cannot load libpcap ('{}'; Debian: apt-get install libpcap0.8): {}", CSIPOS_PCAP_SONAME, why ? why : "unknown reason");
    }
    auto symbol = [&](const char* name) {
      void* f = ::dlsym(library, name);
      if (f == nullptr) raise("libpcap ('{}') has no {}", CSIPOS_PCAP_SONAME, name);
      return f;
    };
    return libpcap{reinterpret_cast<decltype(&pcap_open_offline_with_tstamp_precision)>(symbol("pcap_open_offline_with_tstamp_precision")),
                   reinterpret_cast<decltype(&pcap_fopen_offline_with_tstamp_precision)>(symbol("pcap_fopen_offline_with_tstamp_precision")),
                   reinterpret_cast<decltype(&pcap_close)>(symbol("pcap_close")),
                   reinterpret_cast<decltype(&pcap_datalink)>(symbol("pcap_datalink")),
                   reinterpret_cast<decltype(&pcap_next_ex)>(symbol("pcap_next_ex"))};
  }();
  return functions;
}

}  // namespace

struct pcap_reader::impl {
  pcap_t* handle = nullptr;
  std::FILE* memory = nullptr;  // fmemopen stream for in-memory captures (pcap_close closes it)
  std::string name;
  // In-memory classic pcap files are walked directly (libpcap's per-record stdio reads cost more
  // than decoding the CSI); pcapng and streamed files go through libpcap.
  std::span<const std::uint8_t> bytes;
  std::size_t at = 0;
  bool direct = false, swapped = false, nano = false;
  int link = 0;
  ~impl() {
    if (handle != nullptr) pcap().close(handle);
  }
  std::uint32_t read32(std::size_t offset) const {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + offset, 4);
    return swapped ? __builtin_bswap32(v) : v;
  }
};

namespace {
// libpcap's limit for one record (MAXIMUM_SNAPLEN): a larger length means a corrupt record.
constexpr std::uint32_t max_record_bytes = 262144;
}  // namespace

pcap_reader::pcap_reader(const std::filesystem::path& path) : impl_(std::make_unique<impl>()) {
  char err[PCAP_ERRBUF_SIZE] = {};
  impl_->name = path.string();
  impl_->handle = pcap().open_offline(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, err);
  if (impl_->handle == nullptr) raise("cannot read '{}': {}", path.string(), err);
}

pcap_reader::pcap_reader(std::span<const std::uint8_t> bytes, std::string_view name) : impl_(std::make_unique<impl>()) {
  char err[PCAP_ERRBUF_SIZE] = {};
  impl_->name = name;
  if (bytes.empty()) raise("cannot read '{}': empty capture", name);
  if (bytes.size() >= 24) {
    std::uint32_t magic;
    std::memcpy(&magic, bytes.data(), 4);
    const bool known = magic == 0xa1b2c3d4u || magic == 0xa1b23c4du || magic == 0xd4c3b2a1u || magic == 0x4d3cb2a1u;
    if (known) {
      auto& m = *impl_;
      m.swapped = magic == 0xd4c3b2a1u || magic == 0x4d3cb2a1u;
      m.nano = magic == 0xa1b23c4du || magic == 0x4d3cb2a1u;
      m.bytes = bytes;
      m.at = 24;
      m.link = static_cast<int>(m.read32(20) & 0x0fffffffu);  // upper bits: FCS flags (pcap-linktype)
      if (m.link == 101) m.link = DLT_RAW;  // LINKTYPE_RAW in files is DLT_RAW in the API
      m.direct = true;
      return;
    }
  }
  // fmemopen takes a non-const buffer but never writes to it in "rb" mode; the caller keeps the
  // bytes alive while the reader exists (no copy: this is the fuzzing and benchmark path).
  const auto& lib = pcap();  // before fmemopen: a failed load must not leak the stream
  impl_->memory = fmemopen(const_cast<std::uint8_t*>(bytes.data()), bytes.size(), "rb");
  if (impl_->memory == nullptr) raise("cannot read '{}': fmemopen failed", name);
  impl_->handle = lib.fopen_offline(impl_->memory, PCAP_TSTAMP_PRECISION_NANO, err);
  if (impl_->handle == nullptr) {
    std::fclose(impl_->memory);
    raise("cannot read '{}': {}", name, err);
  }
}

pcap_reader::~pcap_reader() = default;

int pcap_reader::link_type() const { return impl_->direct ? impl_->link : pcap().datalink(impl_->handle); }

std::optional<pcap_packet> pcap_reader::next() {
  if (impl_->direct) {
    auto& m = *impl_;
    if (m.at == m.bytes.size()) return std::nullopt;
    if (m.bytes.size() - m.at < 16) {
      truncated_ = true;
      m.at = m.bytes.size();
      return std::nullopt;
    }
    const std::uint32_t sec = m.read32(m.at), frac = m.read32(m.at + 4), incl = m.read32(m.at + 8);
    if (incl > max_record_bytes || m.bytes.size() - m.at - 16 < incl) {
      truncated_ = true;
      m.at = m.bytes.size();
      return std::nullopt;
    }
    const auto data = m.bytes.subspan(m.at + 16, incl);
    m.at += 16 + incl;
    return pcap_packet{static_cast<double>(sec) + (m.nano ? 1e-9 : 1e-6) * static_cast<double>(frac), data};
  }
  pcap_pkthdr* header = nullptr;
  const u_char* data = nullptr;
  const int rc = pcap().next_ex(impl_->handle, &header, &data);
  if (rc == 1) {
    return pcap_packet{static_cast<double>(header->ts.tv_sec) + 1e-9 * static_cast<double>(header->ts.tv_usec),
                       std::span<const std::uint8_t>(data, header->caplen)};
  }
  // -2: end of file; -1: a read error, which for a file means a record cut short.
  if (rc == -1) truncated_ = true;
  return std::nullopt;
}

std::optional<udp_datagram> udp_in_packet(int link_type, std::span<const std::uint8_t> b) {
  std::size_t ip = 0;
  const auto be16 = [&](std::size_t at) { return static_cast<std::uint16_t>((b[at] << 8) | b[at + 1]); };
  switch (link_type) {
    case DLT_EN10MB: {
      if (b.size() < 14) return std::nullopt;
      std::size_t at = 12;
      std::uint16_t type = be16(at);
      while ((type == 0x8100 || type == 0x88a8) && b.size() >= at + 6) {  // VLAN tags
        at += 4;
        type = be16(at);
      }
      if (type != 0x0800) return std::nullopt;
      ip = at + 2;
      break;
    }
    case DLT_RAW:
    case 14:  // DLT_RAW's value on OpenBSD
      ip = 0;
      break;
    case DLT_LINUX_SLL:
      if (b.size() < 16 || be16(14) != 0x0800) return std::nullopt;
      ip = 16;
      break;
    default:
      return std::nullopt;
  }
  if (b.size() < ip + 20 || (b[ip] >> 4) != 4) return std::nullopt;
  const std::size_t ihl = static_cast<std::size_t>(b[ip] & 0xf) * 4;
  const std::size_t total = be16(ip + 2);
  if (ihl < 20 || total < ihl + 8 || b.size() < ip + total || b[ip + 9] != 17) return std::nullopt;
  if ((be16(ip + 6) & 0x3fff) != 0) return std::nullopt;  // a fragment
  const std::size_t udp = ip + ihl;
  const std::size_t udp_len = be16(udp + 4);
  if (udp_len < 8 || udp + udp_len > ip + total) return std::nullopt;
  return udp_datagram{be16(udp), be16(udp + 2), b.subspan(udp + 8, udp_len - 8)};
}

}  // namespace csipos::capture
