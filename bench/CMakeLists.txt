# SPDX-License-Identifier: MIT
# Kernel benchmarks (Google Benchmark). End-to-end comparisons with the Python peers are the
# scripts next to this file (run_*.sh).
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE csipos::sim benchmark::benchmark)
csipos_target_defaults(bench_sim)
add_executable(bench_features bench_features.cpp)
target_link_libraries(bench_features PRIVATE csipos::features benchmark::benchmark)
csipos_target_defaults(bench_features)
add_executable(feature_similarity feature_similarity.cpp)
target_link_libraries(feature_similarity PRIVATE csipos::features csipos::sim)
csipos_target_defaults(feature_similarity)
if(CSIPOS_WITH_TORCH)
  find_package(Torch REQUIRED)
  add_executable(bench_nn bench_nn.cpp)
  target_link_libraries(bench_nn PRIVATE csipos::nn ${TORCH_LIBRARIES} benchmark::benchmark)
  target_include_directories(bench_nn PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(bench_nn PRIVATE -Wno-conversion -Wno-shadow -Wno-pedantic -Wno-unused-parameter)
endif()
