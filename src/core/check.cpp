// SPDX-License-Identifier: MIT
#include "csipos/core/check.h"

namespace csipos::detail {

void check_failed(const char* file, int line, const char* condition, const std::string& detail) {
  std::string message = fmt::format("internal error at {}:{}: check '{}' failed", file, line,
                                    condition);
  if (!detail.empty()) message += ": " + detail;
  throw internal_error(message);
}

}  // namespace csipos::detail
