// SPDX-License-Identifier: MIT
#include "progress_bar.h"

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>

namespace csipos::app {

progress_bar::progress_bar(std::string label, std::string unit, std::FILE* out)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      out_(out),
      interactive_(::isatty(::fileno(out)) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

progress_bar::~progress_bar() { finish(); }

void progress_bar::update(std::size_t done, std::size_t total) {
  done_ = done;
  total_ = total;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double fraction = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
  if (interactive_) {
    // Redraw at most 10 times a second, and always at the end.
    if (done < total && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    constexpr int width = 30;
    const int filled = static_cast<int>(fraction * width);
    fmt::print(out_, "\r{} [{}{}] {:3.0f}% {}/{} {} {:.0f}/s ETA {:.0f}s  ", label_,
               std::string(static_cast<std::size_t>(filled), '#'),
               std::string(static_cast<std::size_t>(width - filled), ' '), 100 * fraction, done,
               total, unit_, rate, eta);
    std::fflush(out_);
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    fmt::print(out_, "{} {:3.0f}% {}/{} {} ({:.0f}/s)\n", label_, 100 * fraction, done, total,
               unit_, rate);
  }
}

void progress_bar::finish() {
  if (finished_) return;
  finished_ = true;
  if (interactive_ && total_ > 0) fmt::print(out_, "\n");
}

}  // namespace csipos::app
