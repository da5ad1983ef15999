# SPDX-License-Identifier: MIT
# One libFuzzer target per parser (clang only: configure with CC=clang CXX=clang++ and
# CSIPOS_SANITIZE=address;undefined;fuzzer-no-link; scripts/fuzz.sh does this).
foreach(name nexmon intel5300 esp32)
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_link_libraries(${name}_fuzz PRIVATE csipos::io)
  csipos_target_defaults(${name}_fuzz)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
