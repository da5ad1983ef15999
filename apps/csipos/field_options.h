// SPDX-License-Identifier: MIT
// Declares a configuration's command-line options from its field list (core/fields.h): one
// option per field with a flag, its default shown, its range checked with the flag named.
#pragma once

#include "csipos/core/fields.h"

#include <CLI/CLI.hpp>

#include <string>
#include <type_traits>

namespace csipos::app {

/// The CLI check of a field's range: the value as typed, then the range ("value 0; must be >= 1").
/// CLI11's own range checks print the type's whole range, a 309-digit number for doubles.
inline CLI::Validator range_check(const field_info& info) {
  return CLI::Validator(
      [info](std::string& text) -> std::string {
        try {
          std::size_t used = 0;
          const double v = std::stod(text, &used);
          if (used == text.size() && in_range(v, info)) return {};
        } catch (const std::exception&) {
        }
        return "value " + text + "; " + range_text(info);
      },
      "");
}

/// The same for options outside field lists.
inline CLI::Validator at_least(double min) { return range_check(field_info{.min = min}); }

class cli_field_binder {
 public:
  explicit cli_field_binder(CLI::App& command) : command_(command) {}

  template <typename T>
  void field(const char*, T& value, const field_info& info) {
    if (info.flag == nullptr) return;
    if constexpr (std::is_same_v<T, bool>) {
      command_.add_flag(info.flag, value, info.help);
    } else {
      auto* option = command_.add_option(info.flag, value, info.help)->capture_default_str();
      if (!range_text(info).empty()) option->check(range_check(info));
    }
  }

 private:
  CLI::App& command_;
};

}  // namespace csipos::app
