// SPDX-License-Identifier: MIT
#include "csipos/io/output_path.h"

#include "csipos/core/error.h"
#include "hdf5_support_impl.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string_view>

namespace csipos::io {

namespace {

// The "format" attribute each csipos HDF5 writer puts on its file's root.
std::string_view format_attribute(output_kind kind) {
  switch (kind) {
    case output_kind::dataset: return "csipos-dataset";
    case output_kind::predictions: return "csipos-predictions";
    case output_kind::model: return "csipos-model";
    case output_kind::features: return "csipos-features";
    case output_kind::fusion_weights: return "csipos-fusion-weights";
    case output_kind::fusion_calibration: return "csipos-fusion-calibration";  // a JSON "format" key
    case output_kind::position_lines:
    case output_kind::evaluation_json: return {};
  }
  return {};
}

std::string kind_name(output_kind kind) {
  switch (kind) {
    case output_kind::dataset: return "a csipos dataset";
    case output_kind::predictions: return "a csipos prediction file";
    case output_kind::model: return "a csipos model checkpoint";
    case output_kind::features: return "a csipos feature file";
    case output_kind::fusion_weights: return "a csipos NN-fusion weights file";
    case output_kind::position_lines: return "fusion-service positions (JSON lines)";
    case output_kind::evaluation_json: return "an evaluate summary (JSON)";
    case output_kind::fusion_calibration: return "a csipos fusion calibration (JSON)";
  }
  return "?";
}

// What an existing, non-empty regular file is, as kind_name says it; empty: of `kind`.
std::string other_kind_of(const std::filesystem::path& path, output_kind kind) {
  const auto want = format_attribute(kind);
  hdf5::silence_library_errors();
  const bool hdf5_file = H5::H5File::isHdf5(path.string()) > 0;
  if (kind == output_kind::position_lines || kind == output_kind::evaluation_json || kind == output_kind::fusion_calibration) {
    if (hdf5_file) return "an HDF5 file";
    // Our own output is small (one summary) or begins with a position message: at most 1 MB is read.
    std::ifstream in(path, std::ios::binary);
    std::string text(1 << 20, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (text.find_first_not_of(" \t\r\n") == std::string::npos) return {};  // whitespace only
    const bool lines = kind == output_kind::position_lines;
    const auto j = nlohmann::json::parse(lines ? text.substr(0, text.find('\n')) : text, nullptr, false);
    const auto has = [&](std::initializer_list<const char*> keys) {
      return j.is_object() && std::all_of(keys.begin(), keys.end(), [&](const char* k) { return j.contains(k); });
    };
    if (kind == output_kind::fusion_calibration) {
      if (has({"format"}) && j["format"] == want) return {};
    } else if (lines ? has({"v", "site", "position"}) : has({"n", "mean_m", "pred"})) {
      return {};
    }
    return j.is_discarded() ? "not a JSON file" : "another JSON file";
  }
  if (!hdf5_file) return "not an HDF5 file";
  try {
    const H5::H5File f(path.string(), H5F_ACC_RDONLY);
    if (!f.attrExists("format")) return "an HDF5 file csipos did not write";
    const auto format = hdf5::read_string_attribute(f, "format", path.string());
    if (format == want) return {};
    for (const auto k : {output_kind::dataset, output_kind::predictions, output_kind::model, output_kind::features,
                         output_kind::fusion_weights}) {
      if (format == format_attribute(k)) return kind_name(k);
    }
    return fmt::format("an HDF5 file of format '{}'", format);
  } catch (const H5::Exception& e) {
    return fmt::format("an HDF5 file that cannot be read ({})", hdf5::describe(e));
  } catch (const error&) {
    return "an HDF5 file csipos did not write";
  }
}

}  // namespace

void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs, output_kind kind) {
  namespace fs = std::filesystem;
  if (output.empty()) raise("an output file name is empty");
  std::error_code ec;
  for (const auto& in : inputs) {
    if (fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec)) {
      raise("'{}' is also an input ('{}'); write the output to another file", output.string(), in.string());
    }
  }
  if (fs::is_directory(output, ec)) raise("'{}' is a directory; name a file to write", output.string());
  // The output is written beside itself and renamed over: that would replace a link (and leave
  // its target stale) or a device or pipe (and never write to it).
  if (fs::is_symlink(fs::symlink_status(output, ec))) {
    raise("'{}' is a symbolic link (to '{}'); name the file to write itself", output.string(), fs::read_symlink(output, ec).string());
  }
  if (fs::exists(fs::symlink_status(output, ec)) && !fs::is_regular_file(fs::symlink_status(output, ec))) {
    raise("'{}' is not a regular file (a device, pipe or socket); name a file to write", output.string());
  }
  // A file of another kind is someone's data, not this command's last output.
  if (fs::is_regular_file(output, ec) && fs::file_size(output, ec) > 0 && !ec) {
    if (const auto other = other_kind_of(output, kind); !other.empty()) {
      raise("'{}' exists and is {}{} {}: name another output file, or remove it first", output.string(), other,
            other.starts_with("not ") ? ", so not" : ", not", kind_name(kind));
    }
  }
  const auto dir = output.has_parent_path() ? output.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) raise("cannot write '{}': directory '{}' does not exist", output.string(), dir.string());
  if (::access(dir.c_str(), W_OK) != 0) raise("cannot write '{}': directory '{}' is not writable", output.string(), dir.string());
  // What access() cannot tell (a read-only or special file system, /proc): a file created there
  // and removed again, as the real output's temporary file will be.
  const auto probe = fs::path(output.string() + fmt::format(".probe-{}", ::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) raise("cannot write '{}': {}", output.string(), std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace csipos::io
