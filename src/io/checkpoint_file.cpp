// SPDX-License-Identifier: MIT
#include "csipos/io/checkpoint_file.h"

#include "csipos/core/error.h"
#include "hdf5_support_impl.h"

#include "content_digest_impl.h"

#include <array>
#include <bit>
#include <cmath>
#include <fstream>
#include <span>

namespace csipos::io {
namespace {

constexpr const char* format_name = "csipos-model";
constexpr std::int64_t container_version = 2;

// XXH3-64 over the metadata and every layer, the part the deployed path trusts: at ~10 GB/s
// it checks a paper-sized network's 8 MB in about a millisecond, where FNV-1a byte by byte took
// 15 ms of the agent's start-up.
std::uint64_t checksum(const checkpoint_file& c) {
  content_digest d;  // the raw bytes in order, no length prefixes: the layout files since version 2 hold
  d.add_values(std::span<const char>(c.metadata));
  for (const auto& l : c.layers) {
    d.add_values(l.weight);
    d.add_values(l.bias);
    const std::uint8_t relu = l.relu ? 1 : 0;
    d.add_values(std::span<const std::uint8_t>(&relu, 1));
  }
  return d.value();
}

// Whether every value is finite: its exponent bits not all set. On the bits, so the loop
// vectorises (std::isfinite does not): 17 MB of an agent's weights are checked at every start.
bool all_finite(const std::vector<float>& values) {
  std::uint32_t all_ones = 0;
  for (const float v : values) {
    const auto bits = std::bit_cast<std::uint32_t>(v);
    all_ones |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return all_ones == 0;
}

// The rules a file must satisfy, for the writer (never write what the reader refuses) and the
// reader; `where` names the file.
void check_layers(const std::vector<checkpoint_layer>& layers, const std::string& where) {
  if (layers.empty()) raise("{}: the inference form has no layers", where);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const auto& l = layers[i];
    if (l.in == 0 || l.out == 0 || l.weight.size() != l.in * l.out || l.bias.size() != l.out) {
      raise("{}: /inference/{} is [{}, {}] with {} weights and {} biases", where, i, l.out, l.in, l.weight.size(), l.bias.size());
    }
    if (i > 0 && layers[i - 1].out != l.in) raise("{}: /inference/{} takes {} inputs, layer {} gives {}", where, i, l.in, i - 1, layers[i - 1].out);
    for (const auto* values : {&l.weight, &l.bias}) {
      if (!all_finite(*values)) raise("{}: /inference/{} holds a non-finite value", where, i);
    }
  }
}

std::vector<std::uint8_t> read_bytes(const H5::H5File& f, const char* name, const std::string& where) {
  if (!f.nameExists(name)) raise("{}: missing /{}", where, name);
  const H5::DataSet s = f.openDataSet(name);
  const auto dims = hdf5::dims_of(s);
  if (dims.size() != 1) raise("{}: /{} must be 1-D bytes", where, name);
  std::vector<std::uint8_t> out(dims[0]);
  if (!out.empty()) s.read(out.data(), H5::PredType::NATIVE_UINT8);
  return out;
}

std::vector<float> read_floats(const H5::Group& g, const char* name, const std::string& where, std::vector<hsize_t>& dims) {
  if (!g.nameExists(name)) raise("{}: missing {}", where, name);
  const H5::DataSet s = g.openDataSet(name);
  dims = hdf5::dims_of(s);
  std::size_t n = 1;
  for (const auto d : dims) n *= d;
  std::vector<float> out(n);
  if (n > 0) s.read(out.data(), H5::PredType::NATIVE_FLOAT);
  return out;
}

}  // namespace

bool is_torch_archive(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 4> magic{};
  return in.read(magic.data(), magic.size()) && magic == std::array<char, 4>{'P', 'K', 3, 4};
}

void write_checkpoint_file(const std::filesystem::path& path, const checkpoint_file& c) {
  hdf5::silence_library_errors();
  check_layers(c.layers, fmt::format("cannot write '{}'", path.string()));
  hdf5::partial_file out(path, replace_mode::keep_one);  // a checkpoint costs a training to redo
  H5::H5File& f = out.file();
  try {
    hdf5::write_attribute(f, "format", std::string(format_name));
    hdf5::write_attribute(f, "version", container_version);
    hdf5::write_attribute(f, "num_layers", static_cast<std::int64_t>(c.layers.size()));
    hdf5::write_attribute(f, "xxh3_64", fmt::format("{:016x}", checksum(c)));
    hdf5::write_2d(f, "metadata", H5::PredType::STD_U8LE, H5::PredType::NATIVE_UINT8, c.metadata.data(), c.metadata.size(), 0);
    H5::Group inference = hdf5::create_untimed_group(f, "inference");
    for (std::size_t i = 0; i < c.layers.size(); ++i) {
      const auto& l = c.layers[i];
      H5::Group g = hdf5::create_untimed_group(inference, std::to_string(i));
      hdf5::write_2d(g, "weight", H5::PredType::IEEE_F32LE, H5::PredType::NATIVE_FLOAT, l.weight.data(), l.out, l.in);
      hdf5::write_2d(g, "bias", H5::PredType::IEEE_F32LE, H5::PredType::NATIVE_FLOAT, l.bias.data(), l.out, 0);
      hdf5::write_attribute(g, "relu", std::int64_t{l.relu ? 1 : 0});
    }
    hdf5::write_2d(f, "torch_archive", H5::PredType::STD_U8LE, H5::PredType::NATIVE_UINT8, c.torch_archive.data(),
                   c.torch_archive.size(), 0);
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", path.string(), hdf5::describe(e));
  }
  out.commit();
}

checkpoint_file read_checkpoint_file(const std::filesystem::path& path, bool with_torch_archive) {
  hdf5::silence_library_errors();
  const std::string where = fmt::format("cannot read '{}'", path.string());
  if (std::filesystem::is_regular_file(path) && is_torch_archive(path)) {
    raise("{}: a checkpoint of an earlier csipos (a bare LibTorch archive, without its inference form); "
          "`csipos upgrade-model --in {} --out NEW.ckpt` converts it", where, path.string());
  }
  checkpoint_file c;
  try {
    hdf5::check_input_file(path, where);
    const H5::H5File f(path.string(), H5F_ACC_RDONLY);
    if (!f.attrExists("format") || hdf5::read_string_attribute(f, "format", where) != format_name) {
      raise("{}: not a csipos checkpoint (attribute 'format' is not '{}')", where, format_name);
    }
    if (const auto v = hdf5::read_integer_attribute(f, "version", where); v != container_version) {
      raise("{}: checkpoint file version {}; this csipos reads version {}", where, v, container_version);
    }
    const auto num_layers = hdf5::read_integer_attribute(f, "num_layers", where);
    if (num_layers < 1 || num_layers > 64) raise("{}: attribute 'num_layers' = {}; must be in [1, 64]", where, num_layers);
    const auto metadata = read_bytes(f, "metadata", where);
    c.metadata.assign(metadata.begin(), metadata.end());
    if (!f.nameExists("inference")) raise("{}: missing group /inference", where);
    const H5::Group inference = f.openGroup("inference");
    for (std::int64_t i = 0; i < num_layers; ++i) {
      const std::string name = std::to_string(i), at = where + ", /inference/" + name;
      if (!inference.nameExists(name)) raise("{}: missing /inference/{}", where, name);
      const H5::Group g = inference.openGroup(name);
      checkpoint_layer l;
      std::vector<hsize_t> wd, bd;
      l.weight = read_floats(g, "weight", at, wd);
      l.bias = read_floats(g, "bias", at, bd);
      if (wd.size() != 2 || bd.size() != 1 || bd[0] != wd[0]) raise("{}: weight must be [out, in] and bias [out]", at);
      l.out = wd[0];
      l.in = wd[1];
      l.relu = hdf5::read_integer_attribute(g, "relu", at) != 0;
      c.layers.push_back(std::move(l));
    }
    const auto recorded = hdf5::read_string_attribute(f, "xxh3_64", where);
    c.checksum = checksum(c);
    if (recorded != fmt::format("{:016x}", c.checksum)) {
      raise("{}: its metadata or inference layers do not match their checksum; the checkpoint is damaged", where);
    }
    if (with_torch_archive) c.torch_archive = read_bytes(f, "torch_archive", where);
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
  check_layers(c.layers, where);
  return c;
}

}  // namespace csipos::io
