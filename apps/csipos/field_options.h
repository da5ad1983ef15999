// SPDX-License-Identifier: MIT
// Declares a configuration's command-line options from its field list (core/fields.h): one
// option per field with a flag, its default shown, its range checked with the flag named.
#pragma once

#include "csipos/core/fields.h"

#include <CLI/CLI.hpp>

#include <string>
#include <type_traits>

namespace csipos::app {

/// A check for options outside field lists: the value as typed, then "must be >= min" (CLI11's
/// own range checks print the type's whole range, a 309-digit number for doubles).
inline CLI::Validator at_least(double min) {
  const field_info info{.min = min};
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
      const auto range = range_text(info);
      if (!range.empty()) {
        option->check(CLI::Validator(
            [info, range](std::string& text) -> std::string {
              try {
                std::size_t used = 0;
                const double v = std::stod(text, &used);
                if (used == text.size() && in_range(v, info)) return {};
              } catch (const std::exception&) {
              }
              return "value " + text + "; " + range;
            },
            ""));
      }
    }
  }

 private:
  CLI::App& command_;
};

}  // namespace csipos::app
