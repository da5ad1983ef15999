// SPDX-License-Identifier: MIT
// Which executable runs each command: the table the launcher (launcher.cpp) dispatches on and
// every executable's --help lists. Plain constant data, so the launcher needs no library beyond
// libc to read it.
#pragma once

#include <array>
#include <string_view>

namespace csipos::app {

/// A command that runs in an executable beside csipos; `description` is its --help line.
struct sibling_command {
  std::string_view command, description, executable;
};
inline constexpr std::array<sibling_command, 9> sibling_commands{{
    {"train", "train a positioning network on a dataset", "csipos-model"},
    {"predict", "apply a trained model to a dataset", "csipos-model"},
    {"experiment", "train, fuse and evaluate the paper's methods; write a report", "csipos-model"},
    {"upgrade-model", "add the Torch-free inference form to a checkpoint of an earlier csipos", "csipos-model"},
    {"agent", "one AP, live: its CSI (Nexmon frames, FeitCSI or PicoScenes records) into per-packet reports over MQTT", "csipos-agent"},
    {"import", "turn CSI captures (Nexmon pcap, Intel 5300 .dat, ESP32 CSV, FeitCSI or PicoScenes .csi) into a dataset", "csipos-capture"},
    {"match", "pair separately recorded per-AP datasets by position into one multi-AP dataset", "csipos-capture"},
    {"export-nexmon", "write a dataset as the Nexmon UDP frames its APs would have sent (pcap per AP)", "csipos-capture"},
    {"fusion-service", "the central processor, live: fuse the APs' reports over MQTT into positions", "csipos-live"},
}};
/// The executable of every other command (the batch commands on datasets) and of `csipos`,
/// `csipos --help` and `csipos --version`.
inline constexpr std::string_view batch_executable = "csipos-batch";

}  // namespace csipos::app
