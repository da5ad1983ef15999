# SPDX-License-Identifier: MIT
# One libFuzzer target per parser - the captures' and the live system's reports (clang only:
# configure with CC=clang CXX=clang++ and
# CSIPOS_SANITIZE=address;undefined;fuzzer-no-link; scripts/fuzz.sh does this).
foreach(name nexmon intel5300 esp32 feitcsi picoscenes)
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_link_libraries(${name}_fuzz PRIVATE csipos::capture)
  csipos_target_defaults(${name}_fuzz)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(report_fuzz report_fuzz.cpp)
target_link_libraries(report_fuzz PRIVATE csipos::live)
csipos_target_defaults(report_fuzz)
target_link_options(report_fuzz PRIVATE -fsanitize=fuzzer)
