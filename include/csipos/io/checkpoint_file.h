// SPDX-License-Identifier: MIT
// The checkpoint file that `csipos train` writes (docs/training.md), as HDF5:
//   /metadata        uint8 [n]          the model's JSON metadata (model/checkpoint.h): spec,
//                                       grid, training-data signature, report
//   /inference/<i>   group, i = 0..L-1  layer i of the folded inference form: weight float32
//                                       [out, in], bias float32 [out], attribute relu (0/1)
//   /torch_archive   uint8 [m]          the network as LibTorch saved it, for training on
// Root attributes: format = "csipos-model", version = 2, num_layers, and xxh3_64 (XXH3-64 over
// the metadata's bytes, then every layer's weight and bias bytes and ReLU flag in order, as 16
// hex digits: a damaged header or layer is caught on read). Everything but the LibTorch archive is read without LibTorch: that
// is the deployed path (the agent, the locator). Version 1 checkpoints are a bare LibTorch
// archive (a zip file); is_torch_archive tells them apart.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace csipos::io {

/// One affine layer of the inference form, y = W x + b (nn/dense_network.h reads it).
struct checkpoint_layer {
  std::size_t in = 0, out = 0;
  std::vector<float> weight;  // [out, in]
  std::vector<float> bias;    // [out]
  bool relu = false;
};

struct checkpoint_file {
  std::string metadata;
  std::vector<checkpoint_layer> layers;
  /// Empty when read without it.
  std::vector<std::uint8_t> torch_archive;
  /// The content checksum (XXH3-64 of the metadata and the layers), set by the reader: what
  /// identifies the model as deployed (a live report's model id).
  std::uint64_t checksum = 0;
};

/// Writes atomically (temporary file, flushed, then renamed); throws csipos::error when the
/// layers do not chain or hold a non-finite value.
void write_checkpoint_file(const std::filesystem::path& path, const checkpoint_file& c);

/// Reads a version-2 checkpoint, the LibTorch archive only `with_torch_archive`; throws
/// csipos::error naming the file and the part that is missing, damaged or does not match its
/// checksum. A version-1 checkpoint is an error that says how to convert it.
checkpoint_file read_checkpoint_file(const std::filesystem::path& path, bool with_torch_archive);

/// Whether `path` is a version-1 checkpoint: a bare LibTorch archive (a zip file).
bool is_torch_archive(const std::filesystem::path& path);

}  // namespace csipos::io
