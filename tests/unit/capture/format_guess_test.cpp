// SPDX-License-Identifier: MIT
// Which format a file is, from its first bytes: constructed headers of each format, text and
// noise that are none, and every real capture of the fixtures recognised as its own format.
#include "csipos/capture/format_guess.h"
#include "csipos/io/text_file.h"
#include "unit/capture/intel5300_writer.h"
#include "unit/io/golden_support.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string_view>

namespace csipos::capture {
namespace {

using io::testing_support::fixtures_dir;

std::vector<std::uint8_t> bytes_of(std::string_view text) { return {text.begin(), text.end()}; }

void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); }

TEST(format_guess, each_formats_own_layout_is_recognised) {
  std::vector<std::uint8_t> pcap(24, 0);
  put32(pcap, 0, 0xa1b2c3d4u);
  EXPECT_EQ(guess_capture_format(pcap), capture_format::nexmon);
  put32(pcap, 0, 0x0a0d0d0au);  // pcapng
  EXPECT_EQ(guess_capture_format(pcap), capture_format::nexmon);

  std::vector<std::uint8_t> pico(16, 0);
  put32(pico, 0, 12);
  put32(pico, 4, picoscenes_frame_magic);
  EXPECT_EQ(guess_capture_format(pico), capture_format::picoscenes);

  std::vector<std::uint8_t> feit(feitcsi_header_bytes, 0);
  feit[46] = 2, feit[47] = 1;
  put32(feit, 52, 56);
  put32(feit, 0, 4 * 56 * 2);
  EXPECT_EQ(guess_capture_format(feit), capture_format::feitcsi);
  put32(feit, 0, 4 * 56 * 2 + 4);  // sizes that disagree: not FeitCSI's
  EXPECT_EQ(guess_capture_format(feit), std::nullopt);

  // A 5300 log may begin with records of other codes: the first beamforming one decides.
  std::vector<std::uint8_t> log = {0x00, 0x03, 0xc1, 0x00, 0x00};
  io::testing_support::bfee_record r;
  r.raw_csi.assign(2 * 30 * 6, 1);
  io::testing_support::append_intel5300_record(log, r);
  EXPECT_EQ(guess_capture_format(log), capture_format::intel5300);

  EXPECT_EQ(guess_capture_format(bytes_of("type,role,mac\nCSI_DATA,STA,aa:bb:cc:dd:ee:ff\n")), capture_format::esp32);
  EXPECT_EQ(guess_capture_format(bytes_of("CSI_DATA,STA,aa:bb:cc:dd:ee:ff\n")), capture_format::esp32);
}

TEST(format_guess, text_noise_and_nothing_are_no_format) {
  EXPECT_EQ(guess_capture_format(std::span<const std::uint8_t>()), std::nullopt);
  EXPECT_EQ(guess_capture_format(bytes_of("file,x,y\np1.dat,1,2\n")), std::nullopt);
  EXPECT_EQ(guess_capture_format(bytes_of("\x01\x02")), std::nullopt);
  std::vector<std::uint8_t> zeros(4096, 0);
  EXPECT_EQ(guess_capture_format(zeros), std::nullopt);
}

TEST(format_guess, the_hint_names_another_format_only) {
  const auto dir = std::filesystem::path(testing::TempDir()) / "format_guess";
  std::filesystem::create_directories(dir);
  const auto path = dir / "log.csv";
  std::ofstream(path) << "CSI_DATA,STA,aa:bb:cc:dd:ee:ff\n";
  EXPECT_EQ(other_format_hint(capture_format::esp32, path), "");
  EXPECT_EQ(other_format_hint(capture_format::feitcsi, path),
            fmt::format("; '{}' reads as an ESP32-CSI-Tool capture (csipos import esp32)", path.string()));
  EXPECT_EQ(other_format_hint(capture_format::feitcsi, dir / "missing.csi"), "");
}

// Every real capture is recognised as its own format, and as no other.
TEST(format_guess_fixture, every_real_capture_is_its_own_format) {
  CSIPOS_REQUIRE_FIXTURES();
  const std::pair<const char*, capture_format> files[] = {
      {"nexmon/example_4339.pcap", capture_format::nexmon},       {"nexmon/example_43455c0.pcap", capture_format::nexmon},
      {"nexmon/example_4358.pcap", capture_format::nexmon},       {"intel5300/example.dat", capture_format::intel5300},
      {"intel5300/log.all_csi.6.7.6.dat", capture_format::intel5300}, {"feitcsi/HT20_2452.csi", capture_format::feitcsi},
      {"feitcsi/HESU160_5500.csi", capture_format::feitcsi},      {"esp32/example_data.csv", capture_format::esp32},
      {"esp32/example_100hz_pitraffic.csv", capture_format::esp32}};
  for (const auto& [name, format] : files) {
    SCOPED_TRACE(name);
    const auto bytes = io::read_file_bytes(fixtures_dir / name);
    EXPECT_EQ(guess_capture_format(bytes), format);
  }
  for (const auto& entry : std::filesystem::directory_iterator(fixtures_dir / "picoscenes")) {
    if (entry.path().extension() != ".csi") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_EQ(guess_capture_format(io::read_file_bytes(entry.path())), capture_format::picoscenes);
  }
}

}  // namespace
}  // namespace csipos::capture
