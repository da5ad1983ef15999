// SPDX-License-Identifier: MIT
// A small terminal progress bar (no packaged C++ library provides one). On a terminal it
// redraws one line; elsewhere (CI logs, pipes) it prints a line every 10 %.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace csipos::app {

class progress_bar {
 public:
  /// `label` leads the line; `unit` names what is counted ("rows").
  progress_bar(std::string label, std::string unit, std::FILE* out = stderr);
  ~progress_bar();
  /// Reports `done` of `total`.
  void update(std::size_t done, std::size_t total);
  /// Ends the line (called by the destructor too).
  void finish();

 private:
  std::string label_, unit_;
  std::FILE* out_;
  bool interactive_;
  bool finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::size_t done_ = 0, total_ = 0;
};

}  // namespace csipos::app
