// SPDX-License-Identifier: MIT
// Field lists: a persisted configuration describes its fields once - key, allowed range, the
// CLI flag and help that set it - in a `visit_fields(visitor, config)` function next to the
// struct. Visitors then write it to JSON, read it back (every saved field restored), validate
// it (errors name the field) and declare its command-line options (errors name the flag), so a
// field, its default and its range live in one place.
//
// A field is a number, a bool, a string, an enumeration, a std::vector or std::optional of one
// of those, or a section: another configuration with its own field list, visited with
// `v.section(key, member)`. An enumeration E is written by its name: `to_string(E)` and
// `parse(const std::string&, E&)` must be found next to it (argument-dependent lookup).
#pragma once

#include "csipos/core/error.h"

#include <fmt/format.h>

#include <cstddef>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

namespace csipos {

/// How one field is checked and set from the command line.
struct field_info {
  /// The option that sets it ("--epochs"; CLI11 names, "--compact,!--full-features" for a flag
  /// and its negation), or nullptr when the CLI does not expose it.
  const char* flag = nullptr;
  const char* help = "";
  /// Allowed values [min, max] (of every entry, for a vector); an open end excludes the bound.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;
  /// Allowed number of entries of a vector field.
  std::size_t min_count = 0, max_count = std::numeric_limits<std::size_t>::max();
  /// How the command line spells an empty optional ("all"); nullptr: the option is left out.
  const char* none = nullptr;
};

namespace detail {
template <typename T>
struct is_vector : std::false_type {};
template <typename T>
struct is_vector<std::vector<T>> : std::true_type {};
template <typename T>
struct is_optional : std::false_type {};
template <typename T>
struct is_optional<std::optional<T>> : std::true_type {};
template <typename T>
struct is_enum_vector : std::false_type {};
template <typename E>
struct is_enum_vector<std::vector<E>> : std::is_enum<E> {};
template <typename T>
inline constexpr bool is_number_v = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;
}  // namespace detail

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

/// The allowed entry count of `info` as text: "5", "1 to 3", "at least 1".
inline std::string count_text(const field_info& info) {
  if (info.min_count == info.max_count) return fmt::format("{}", info.min_count);
  if (info.max_count == std::numeric_limits<std::size_t>::max()) return fmt::format("at least {}", info.min_count);
  return fmt::format("{} to {}", info.min_count, info.max_count);
}

/// Whether `value` lies in the range of `info`. NaN never does, nor an infinity: no setting means
/// "unbounded" by inf (`--track-q inf` made every tracked position NaN).
inline bool in_range(double value, const field_info& info) {
  if (!std::isfinite(value)) return false;
  const bool above = info.min_open ? value > info.min : value >= info.min;
  const bool below = info.max_open ? value < info.max : value <= info.max;
  return above && below;
}

/// Why `value` is out of the range of `info`: its range, "must be finite" first for an infinity
/// the range's text would seem to allow ("value inf; must be finite and >= 0").
inline std::string range_text_for(double value, const field_info& info) {
  const std::string range = range_text(info);
  const bool unbounded_side = value > 0 ? info.max == std::numeric_limits<double>::infinity()
                                        : info.min == -std::numeric_limits<double>::infinity();
  if (!std::isinf(value) || !unbounded_side) return range.empty() ? "must be a finite number" : range;
  return range.empty() ? "must be finite" : "must be finite and " + range.substr(8);  // past "must be "
}

/// The validating visitor: throws csipos::error "<prefix>::<key> = <value>; <range>". A section
/// is checked with its key as the prefix.
class field_validator {
 public:
  explicit field_validator(std::string prefix) : prefix_(std::move(prefix)) {}

  template <typename T>
  void field(const char* key, const T& value, const field_info& info) {
    if constexpr (detail::is_number_v<T>) {
      if (!in_range(static_cast<double>(value), info)) {
        raise("{}::{} = {}; {}", prefix_, key, value, range_text_for(static_cast<double>(value), info));
      }
    } else if constexpr (detail::is_optional<T>::value) {
      if (value) field(key, *value, info);
    } else if constexpr (detail::is_vector<T>::value) {
      if (value.size() < info.min_count || value.size() > info.max_count) {
        raise("{}::{} has {} entries; must have {}", prefix_, key, value.size(), count_text(info));
      }
      if constexpr (detail::is_number_v<typename T::value_type>) {
        for (std::size_t i = 0; i < value.size(); ++i) {
          if (!in_range(static_cast<double>(value[i]), info)) {
            raise("{}::{}[{}] = {}; {}", prefix_, key, i, value[i], range_text_for(static_cast<double>(value[i]), info));
          }
        }
      }
    }
  }

  template <typename Config>
  void section(const char* key, const Config& c) {
    field_validator inner(key);
    visit_fields(inner, c);
  }

 private:
  std::string prefix_;
};

/// Writes every field into a JSON object (nlohmann::json or ordered_json); a section becomes a
/// nested object, an empty optional null, an enumeration its name.
template <typename Json>
class json_field_writer {
 public:
  explicit json_field_writer(Json& node) : node_(node) {}

  template <typename T>
  void field(const char* key, const T& value, const field_info&) {
    node_[key] = to_json(value);
  }

  template <typename Config>
  void section(const char* key, const Config& c) {
    json_field_writer inner(node_[key]);
    visit_fields(inner, c);
  }

 private:
  template <typename T>
  static Json to_json(const T& value) {
    if constexpr (std::is_enum_v<T>) {
      return Json(to_string(value));
    } else if constexpr (detail::is_optional<T>::value) {
      return value ? to_json(*value) : Json(nullptr);
    } else if constexpr (detail::is_vector<T>::value) {  // entry by entry: names, nulls
      Json list = Json::array();
      for (const auto& e : value) list.push_back(to_json(e));
      return list;
    } else {
      return Json(value);
    }
  }

  Json& node_;
};

/// Reads every field from a JSON object; a missing field, a wrong type or an unknown enumeration
/// name throws csipos::error naming `where` and the key (keys the list does not name are ignored). With `keep_missing`, a missing field keeps
/// its value (for files written before the field existed).
template <typename Json>
class json_field_reader {
 public:
  json_field_reader(const Json& node, std::string where, bool keep_missing = false)
      : node_(node), where_(std::move(where)), keep_missing_(keep_missing) {}

  template <typename T>
  void field(const char* key, T& value, const field_info&) {
    if (!node_.contains(key)) {
      if (keep_missing_) return;
      raise("{}: field '{}' is missing", where_, key);
    }
    from_json(node_.at(key), key, value);
  }

  template <typename Config>
  void section(const char* key, Config& c) {
    if (!node_.contains(key)) {
      if (keep_missing_) return;
      raise("{}: section '{}' is missing", where_, key);
    }
    if (!node_.at(key).is_object()) raise("{}: section '{}' is not an object", where_, key);
    json_field_reader inner(node_.at(key), where_ + ", " + key, keep_missing_);
    visit_fields(inner, c);
  }

 private:
  template <typename T>
  void from_json(const Json& node, const char* key, T& value) const {
    if constexpr (std::is_enum_v<T>) {
      if (!node.is_string()) raise("{}: field '{}' has the wrong type", where_, key);
      try {
        parse(node.template get<std::string>(), value);
      } catch (const error& e) {
        raise("{}: field '{}': {}", where_, key, e.what());
      }
    } else if constexpr (detail::is_optional<T>::value) {
      if (node.is_null()) {
        value.reset();
      } else {
        typename T::value_type inner{};
        from_json(node, key, inner);
        value = inner;
      }
    } else if constexpr (detail::is_vector<T>::value) {
      if (!node.is_array()) raise("{}: field '{}' has the wrong type (a list)", where_, key);
      value.assign(node.size(), {});
      for (std::size_t i = 0; i < node.size(); ++i) from_json(node[i], key, value[i]);
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!node.is_boolean()) raise("{}: field '{}' has the wrong type (true or false)", where_, key);
      value = node.template get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      // A whole number that fits: 1.9, true or 2^32 for an int is a damaged file, not 1, 1 or 0.
      bool fits = false;
      if (node.is_number_unsigned()) {
        fits = std::in_range<T>(node.template get<std::uint64_t>());
      } else if (node.is_number_integer()) {
        fits = std::in_range<T>(node.template get<std::int64_t>());
      }
      if (!fits) raise("{}: field '{}' = {} is not a whole number in the range of its type", where_, key, node.dump());
      value = node.is_number_unsigned() ? static_cast<T>(node.template get<std::uint64_t>())
                                        : static_cast<T>(node.template get<std::int64_t>());
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!node.is_number()) raise("{}: field '{}' has the wrong type (a number)", where_, key);
      value = node.template get<T>();
    } else {
      if (!node.is_string()) raise("{}: field '{}' has the wrong type (text)", where_, key);
      value = node.template get<std::string>();
    }
  }

  const Json& node_;
  std::string where_;
  bool keep_missing_;
};

}  // namespace csipos
