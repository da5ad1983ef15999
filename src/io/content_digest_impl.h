// SPDX-License-Identifier: MIT
// XXH3-64 over a file's header fields and arrays, as the files record it (root attribute
// xxh3_64, 16 hex digits) and the readers check it: one changed digit in an attribute (a grid
// coordinate, an AP name) or in an array is a damaged file, not another model's output.
#pragma once

#include <xxhash.h>

#include <cstdint>
#include <new>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace csipos::io {

class content_digest {
 public:
  content_digest() : state_(XXH3_createState()) {
    if (state_ == nullptr) throw std::bad_alloc();
    XXH3_64bits_reset(state_);
  }
  ~content_digest() { XXH3_freeState(state_); }
  content_digest(const content_digest&) = delete;
  content_digest& operator=(const content_digest&) = delete;

  /// A field: its length first, so ("ab", "c") and ("a", "bc") differ.
  void add(std::string_view text) {
    add_int(static_cast<std::int64_t>(text.size()));
    XXH3_64bits_update(state_, text.data(), text.size());
  }
  void add_int(std::int64_t v) { XXH3_64bits_update(state_, &v, sizeof v); }
  void add_double(double v) { XXH3_64bits_update(state_, &v, sizeof v); }
  template <typename T>
  void add_values(std::span<const T> values) {
    XXH3_64bits_update(state_, values.data(), values.size_bytes());
  }
  template <typename T>
  void add_values(const std::vector<T>& values) {
    add_values(std::span<const T>(values));
  }
  std::uint64_t value() const { return XXH3_64bits_digest(state_); }
  std::string hex() const {
    static constexpr char digits[] = "0123456789abcdef";
    std::string out(16, '0');
    std::uint64_t v = value();
    for (int i = 15; i >= 0; --i, v >>= 4) out[static_cast<std::size_t>(i)] = digits[v & 0xf];
    return out;
  }

 private:
  XXH3_state_t* state_;
};

}  // namespace csipos::io
