// SPDX-License-Identifier: MIT
// Declares a configuration's command-line options from its field list (core/fields.h): one
// option per field with a flag, its default shown, its range checked with the flag named.
#pragma once

#include "csipos/core/error.h"
#include "csipos/core/fields.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace csipos::app {

/// The CLI check of a field's range: the value as typed, then the range ("value 0; must be >= 1").
/// CLI11's own range checks print the type's whole range, a 309-digit number for doubles.
inline CLI::Validator range_check(const field_info& info) {
  return CLI::Validator(
      [info](std::string& text) -> std::string {
        if (info.none != nullptr && text == info.none) return {};
        try {
          std::size_t used = 0;
          const double v = std::stod(text, &used);
          if (used == text.size()) return in_range(v, info) ? std::string() : "value " + text + "; " + range_text_for(v, info);
        } catch (const std::exception&) {
        }
        return "value " + text + "; " + (range_text(info).empty() ? std::string("must be a number") : range_text(info));
      },
      "");
}

/// The same for options outside field lists.
inline CLI::Validator at_least(double min) { return range_check(field_info{.min = min}); }

/// An optional output file's flag: given, it names a file (an empty name, as from an unset shell
/// variable, is a usage error, not "no output").
inline CLI::Validator output_file_name() {
  return CLI::Validator([](std::string& value) { return value.empty() ? std::string("an output file name is empty") : std::string(); },
                        "FILE");
}

/// The check of an enumeration's name: the parser's own message ("unknown output 'x'; must be
/// probmap or coords").
template <typename E>
CLI::Validator name_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        try {
          E e{};
          parse(text, e);
          return {};
        } catch (const error& ex) {
          return ex.what();
        }
      },
      "");
}

/// Declares the options of every field (and section) with a flag, except the keys in `skip`:
/// those a command sets itself.
class cli_field_binder {
 public:
  explicit cli_field_binder(CLI::App& command, std::initializer_list<const char*> skip = {})
      : command_(command), skip_(skip.begin(), skip.end()) {}

  template <typename T>
  void field(const char* key, T& value, const field_info& info) {
    if (info.flag == nullptr || skipped(key)) return;
    if constexpr (std::is_same_v<T, bool>) {
      // CLI11 shows no default for a flag; a flag that starts on says so.
      command_.add_flag(info.flag, value, value ? std::string(info.help) + " (on by default)" : std::string(info.help));
    } else if constexpr (std::is_enum_v<T>) {
      command_
          .add_option_function<std::string>(
              info.flag, [&value](const std::string& text) { parse(text, value); }, info.help)
          ->default_str(to_string(value))
          ->check(name_check<T>());
    } else if constexpr (std::is_same_v<T, std::optional<std::string>>) {
      // A name or the `none` word ("all").
      const std::string none = info.none != nullptr ? info.none : "";
      command_
          .add_option_function<std::string>(
              info.flag, [&value, none](const std::string& text) { value = text == none ? std::nullopt : std::optional(text); },
              info.help)
          ->default_str(value.value_or(none));
    } else if constexpr (detail::is_optional<T>::value) {
      // A whole number or the `none` word ("all"), parsed as text.
      const std::string none = info.none != nullptr ? info.none : "";
      command_
          .add_option_function<std::string>(
              info.flag,
              [&value, none](const std::string& text) {
                if (text == none) {
                  value.reset();
                } else {
                  value = static_cast<typename T::value_type>(std::stoll(text));
                }
              },
              info.help)
          ->default_str(value ? std::to_string(*value) : none)
          ->check(CLI::Validator(
              [info, none](std::string& text) -> std::string {  // the index fits its type: 2^32 is not AP 0
                if (text == none) return {};
                try {
                  std::size_t used = 0;
                  const long long v = std::stoll(text, &used);
                  if (used == text.size() && std::in_range<typename T::value_type>(v) &&
                      in_range(static_cast<double>(v), info)) {
                    return {};
                  }
                } catch (const std::exception&) {
                }
                return fmt::format("value {}; must be a whole number{}{}", text, range_text(info).empty() ? "" : " " + range_text(info).substr(8), none.empty() ? "" : ", or " + none);
              },
              ""));
    } else if constexpr (detail::is_enum_vector<T>::value) {
      raise("field '{}': a list of names has no command-line form; give it no flag", key);
    } else if constexpr (detail::is_vector<T>::value) {
      auto* option = command_.add_option(info.flag, value, info.help)->capture_default_str();
      const int most = info.max_count > 1000 ? -1 : static_cast<int>(info.max_count);  // -1: unbounded
      option->expected(static_cast<int>(std::max<std::size_t>(info.min_count, 1)), most);
      if (!range_text(info).empty() || std::is_floating_point_v<typename T::value_type>) option->check(range_check(info));
    } else {
      auto* option = command_.add_option(info.flag, value, info.help)->capture_default_str();
      // Every real is checked: a field without a range still takes no NaN or infinity.
      if (!range_text(info).empty() || std::is_floating_point_v<T>) option->check(range_check(info));
    }
  }

  template <typename Config>
  void section(const char*, Config& c) {
    visit_fields(*this, c);
  }

 private:
  bool skipped(const char* key) const {
    return std::any_of(skip_.begin(), skip_.end(), [&](const char* s) { return std::string(s) == key; });
  }

  CLI::App& command_;
  std::vector<const char*> skip_;
};

// Collects "<prefix>::<key>" -> its flag for every field with one (validate_as_options).
struct field_flags {
  std::string prefix;
  std::vector<std::pair<std::string, std::string>> names;
  template <typename T>
  void field(const char* key, const T&, const field_info& info) {
    if (info.flag == nullptr) return;
    const std::string flag = info.flag;
    names.emplace_back(prefix + "::" + key, flag.substr(0, flag.find(',')));
  }
  template <typename C>
  void section(const char*, const C& c) {
    visit_fields(*this, c);
  }
};

/// Options that are alternatives (`--grid N | --grid-file F`): given together, a usage error
/// rather than one of them silently ignored. Either may be absent from `command`.
inline void alternatives(CLI::App& command, const char* a, const char* b) {
  auto* first = command.get_option_no_throw(a);
  auto* second = command.get_option_no_throw(b);
  if (first != nullptr && second != nullptr) first->excludes(second);
}

/// Options that only refine another (`--augment-gain-db` of `--augment`): given without it, a
/// usage error ("--augment-gain-db requires --augment") rather than a setting that does nothing.
inline void refinements_of(CLI::App& command, const char* base, std::initializer_list<const char*> refinements) {
  auto* b = command.get_option_no_throw(base);
  if (b == nullptr) return;
  for (const char* r : refinements) {
    if (auto* option = command.get_option_no_throw(r); option != nullptr) option->needs(b);
  }
}

/// A library message with `config`'s field names ("feature_config::num_taps = 300") written as the
/// flags the user typed ("--taps = 300").
template <typename Config>
std::string with_flags(std::string text, const Config& config, std::string_view prefix) {
  field_flags f{std::string(prefix), {}};
  visit_fields(f, config);
  for (const auto& [field, flag] : f.names) {
    if (const auto at = text.find(field); at != std::string::npos) text.replace(at, field.size(), flag);
  }
  return text;
}

/// Runs `validate(config)` and turns its error into a usage error that names the flags: the
/// library names fields ("aligner_config::aps: ..."), the user typed options ("--aps: ...").
template <typename Config>
void validate_as_options(const Config& config, std::string_view prefix) {
  try {
    validate(config);
  } catch (const error& e) {
    usage("{}", with_flags(e.what(), config, prefix));
  }
}

}  // namespace csipos::app
