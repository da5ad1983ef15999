# SPDX-License-Identifier: MIT
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
csipos_add_module(io
  SOURCES dataset.cpp dataset_chunk.cpp raw_rows.cpp output_path.cpp staged_directory.cpp text_file.cpp feature_file.cpp point_file.cpp prediction_file.cpp fusion_weights_file.cpp hdf5_support.cpp
          nexmon.cpp nexmon_encode.cpp nexmon_grouper.cpp pcap_reader.cpp nexmon_import.cpp csi_capture.cpp capture_dataset.cpp intel5300.cpp esp32.cpp csv_table.cpp ground_truth.cpp match.cpp capture_import.cpp
  DEPS csipos::core
  PRIVATE_DEPS csipos::hdf5 PkgConfig::PCAP)
# The HDF5 C++ headers live under hdf5/serial on Debian.
target_include_directories(csipos_io PRIVATE ${HDF5_INCLUDE_DIRS})
