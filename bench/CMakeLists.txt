# SPDX-License-Identifier: MIT
# Kernel benchmarks (Google Benchmark). End-to-end comparisons with the Python peers are the
# scripts next to this file (run_*.sh).
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE csipos::sim benchmark::benchmark)
csipos_target_defaults(bench_sim)
