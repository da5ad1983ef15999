// SPDX-License-Identifier: MIT
// Capture parsing throughput: the 4366c0 Nexmon fixture (293 packets) and the Intel 5300
// fixture (26 records) decoded and grouped from memory, packets/s; and the copy rate on the
// same byte count, for the limit (bytes in + bytes out at that rate). Peer:
// bench/peers/parse_peer.py (bench/run_parse_bench.sh runs both).
#include "csipos/core/heap_policy.h"
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/picoscenes.h"
#include "csipos/capture/intel5300.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/nexmon_import.h"

#include <benchmark/benchmark.h>

#include <cstring>
#include <filesystem>
#include <vector>

namespace csipos::capture {
using io::read_file_bytes;
namespace {

const std::filesystem::path fixtures{CSIPOS_FIXTURES_DIR};

void bm_nexmon_4366c0(benchmark::State& state) {
  const auto bytes = read_file_bytes(fixtures / "nexmon/example_4366c0.pcap");
  nexmon_import_options o;
  o.decode.chip = nexmon_chip::bcm4366c0;
  std::size_t packets = 0;
  for (auto _ : state) {
    const auto c = import_nexmon_bytes(bytes, o);
    packets += c.report.packets_read;
    benchmark::DoNotOptimize(c.csi.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(packets));
}
BENCHMARK(bm_nexmon_4366c0)->UseRealTime()->Unit(benchmark::kMicrosecond);

// The same from the file (page cache), as `csipos import` reads it.
void bm_nexmon_4366c0_file(benchmark::State& state) {
  nexmon_import_options o;
  o.decode.chip = nexmon_chip::bcm4366c0;
  std::size_t packets = 0;
  for (auto _ : state) {
    const auto c = import_nexmon(fixtures / "nexmon/example_4366c0.pcap", o);
    packets += c.report.packets_read;
    benchmark::DoNotOptimize(c.csi.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(packets));
}
BENCHMARK(bm_nexmon_4366c0_file)->UseRealTime()->Unit(benchmark::kMicrosecond);

void bm_intel5300(benchmark::State& state) {
  const auto bytes = read_file_bytes(fixtures / "intel5300/example.dat");
  std::size_t packets = 0;
  for (auto _ : state) {
    const auto c = import_intel5300_bytes(bytes, {});
    packets += c.report.packets_read;
    benchmark::DoNotOptimize(c.csi.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(packets));
}
BENCHMARK(bm_intel5300)->UseRealTime()->Unit(benchmark::kMicrosecond);

// An importer on a file's bytes in memory, frames/s; and the file's and the CSI's bytes, for the
// limit (bytes in + CSI out at the copy rate).
template <typename Import>
void import_in_memory(benchmark::State& state, const std::vector<std::uint8_t>& bytes, const Import& import) {
  std::size_t frames = 0, csi_bytes = 0;
  for (auto _ : state) {
    const auto c = import(bytes);
    frames += c.report.packets_read;
    csi_bytes = c.csi.size() * sizeof(cf32);
    benchmark::DoNotOptimize(c.csi.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["file_bytes"] = static_cast<double>(bytes.size());
  state.counters["csi_bytes"] = static_cast<double>(csi_bytes);
}

// FeitCSI (AX210) fixtures: VHT80 (40 frames of 242 tones) and HE-SU 160 (26 frames of 1992 tones).
void bm_feitcsi(benchmark::State& state, const char* name) {
  import_in_memory(state, read_file_bytes(fixtures / "feitcsi" / name), [](const auto& b) { return import_feitcsi_bytes(b, {}); });
}
BENCHMARK_CAPTURE(bm_feitcsi, vht80, "VHT80_5500.csi")->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(bm_feitcsi, he160, "HESU160_5500.csi")->UseRealTime()->Unit(benchmark::kMicrosecond);

// PicoScenes, the AX200 fixture: 885 frames of 52 and 56 tones, 2 x 1 (778 kept).
void bm_picoscenes(benchmark::State& state) {
  import_in_memory(state, read_file_bytes(fixtures / "picoscenes/picoscenes_ax200_example.csi"),
                   [](const auto& b) { return import_picoscenes_bytes(b, {}); });
}
BENCHMARK(bm_picoscenes)->UseRealTime()->Unit(benchmark::kMicrosecond);

// The parse's limit on one thread: its bytes moved at the rate a memcpy of the capture's size
// reaches (in cache, as the parse's input and output are). Bytes read + written per second.
void bm_copy_capture_size(benchmark::State& state) {
  const auto bytes = read_file_bytes(fixtures / "nexmon/example_4366c0.pcap");
  std::vector<std::uint8_t> dst(bytes.size());
  for (auto _ : state) {
    std::memcpy(dst.data(), bytes.data(), bytes.size());
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * 2 * bytes.size()));
}
BENCHMARK(bm_copy_capture_size)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace csipos::capture

int main(int argc, char** argv) {
  csipos::use_reusable_heap();  // the CLI's allocator policy (core/heap_policy.h)
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
