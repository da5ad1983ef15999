# SPDX-License-Identifier: MIT
# Real captures into datasets: the capture parsers (Nexmon CSI pcaps, Intel 5300 logs,
# ESP32-CSI-Tool CSV), pcap itself, ground-truth alignment, fingerprint surveys and multi-AP
# matching. libpcap is used here and nowhere else, and not linked: pcap_reader.cpp opens it on
# the first capture it reads (dlopen), so processes that read none (the AP agent without
# --replay) do not map it and the 8 libraries it brings.
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
csipos_add_module(capture
  SOURCES nexmon.cpp nexmon_encode.cpp nexmon_grouper.cpp pcap_reader.cpp nexmon_import.cpp csi_capture.cpp
          capture_dataset.cpp intel5300.cpp esp32.cpp intel_mvm.cpp frame_assembly.cpp feitcsi.cpp picoscenes.cpp record_stream.cpp csv_table.cpp ground_truth.cpp match.cpp capture_import.cpp format_guess.cpp
  DEPS csipos::core csipos::io
  PRIVATE_DEPS ${CMAKE_DL_LIBS})
target_include_directories(csipos_capture PRIVATE ${PCAP_INCLUDE_DIRS})
target_compile_definitions(csipos_capture PRIVATE CSIPOS_PCAP_SONAME="libpcap.so.0.8")
