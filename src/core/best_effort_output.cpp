// SPDX-License-Identifier: MIT
#include "csipos/core/best_effort_output.h"

#include <csignal>

namespace csipos {

void write_best_effort(std::FILE* stream, std::string_view text) noexcept {
  if (stream == nullptr) return;
  std::fwrite(text.data(), 1, text.size(), stream);
  std::fflush(stream);
  std::clearerr(stream);  // a later line may get through (the reader came back)
}

void ignore_sigpipe() { std::signal(SIGPIPE, SIG_IGN); }

}  // namespace csipos
