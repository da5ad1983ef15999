# SPDX-License-Identifier: MIT
# The files csipos reads and writes: HDF5 datasets, features, predictions, NN-fusion weights,
# point files, fingerprints, and the output policy (atomic writes, staged directories).
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
csipos_add_module(io
  SOURCES dataset.cpp dataset_chunk.cpp raw_rows.cpp output_path.cpp file_lock.cpp staged_directory.cpp text_file.cpp feature_file.cpp
          point_file.cpp prediction_file.cpp fusion_weights_file.cpp checkpoint_file.cpp fingerprint.cpp hdf5_support.cpp
  DEPS csipos::core
  PRIVATE_DEPS csipos::hdf5 PkgConfig::XXHASH)
# The HDF5 C++ headers live under hdf5/serial on Debian.
target_include_directories(csipos_io PRIVATE ${HDF5_INCLUDE_DIRS})
