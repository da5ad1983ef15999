// SPDX-License-Identifier: MIT
// Field lists: a persisted configuration describes its fields once - key, allowed range, the
// CLI flag and help that set it - in a `visit_fields(visitor, config)` function next to the
// struct. Visitors then write it to JSON, read it back (every saved field restored), validate
// it (errors name the field) and declare its command-line options (errors name the flag), so a
// field, its default and its range live in one place.
#pragma once

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <limits>
#include <string>
#include <type_traits>

namespace csipos {

/// How one field is checked and set from the command line.
struct field_info {
  /// The option that sets it ("--epochs"), or nullptr when the CLI does not expose it.
  const char* flag = nullptr;
  const char* help = "";
  /// Allowed values [min, max]; an open end excludes the bound.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;
};

/// The range of `info` as text: "must be >= 1", "must be in (0, 1]".
inline std::string range_text(const field_info& info) {
  const bool has_min = info.min > -std::numeric_limits<double>::infinity();
  const bool has_max = info.max < std::numeric_limits<double>::infinity();
  if (has_min && has_max) {
    return fmt::format("must be in {}{:g}, {:g}{}", info.min_open ? "(" : "[", info.min, info.max, info.max_open ? ")" : "]");
  }
  if (has_min) return fmt::format("must be {} {:g}", info.min_open ? ">" : ">=", info.min);
  if (has_max) return fmt::format("must be {} {:g}", info.max_open ? "<" : "<=", info.max);
  return "";
}

/// Whether `value` lies in the range of `info` (NaN never does).
inline bool in_range(double value, const field_info& info) {
  const bool above = info.min_open ? value > info.min : value >= info.min;
  const bool below = info.max_open ? value < info.max : value <= info.max;
  return above && below;
}

/// The validating visitor: throws csipos::error "<prefix>::<key> = <value>; <range>".
class field_validator {
 public:
  explicit field_validator(const char* prefix) : prefix_(prefix) {}

  template <typename T>
  void field(const char* key, const T& value, const field_info& info) {
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (!in_range(static_cast<double>(value), info)) raise("{}::{} = {}; {}", prefix_, key, value, range_text(info));
    }
  }

 private:
  const char* prefix_;
};

/// Writes every field into a JSON object (nlohmann::json or ordered_json).
template <typename Json>
class json_field_writer {
 public:
  explicit json_field_writer(Json& node) : node_(node) {}
  template <typename T>
  void field(const char* key, const T& value, const field_info&) {
    node_[key] = value;
  }

 private:
  Json& node_;
};

/// Reads every field from a JSON object; a missing field or a wrong type throws csipos::error
/// naming `where` and the key.
template <typename Json>
class json_field_reader {
 public:
  json_field_reader(const Json& node, std::string where) : node_(node), where_(std::move(where)) {}
  template <typename T>
  void field(const char* key, T& value, const field_info&) {
    if (!node_.contains(key)) raise("{}: field '{}' is missing", where_, key);
    try {
      node_.at(key).get_to(value);
    } catch (const std::exception&) {
      raise("{}: field '{}' has the wrong type", where_, key);
    }
  }

 private:
  const Json& node_;
  std::string where_;
};

}  // namespace csipos
