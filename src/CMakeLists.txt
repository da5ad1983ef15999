# SPDX-License-Identifier: MIT
# One static library per pipeline stage; DEPS are each module's dependency contract.
csipos_add_module(core
  SOURCES core/check.cpp core/rng.cpp core/ofdm_numerology.cpp core/heap_policy.cpp core/partial_files.cpp core/best_effort_output.cpp core/covariance_check.cpp core/names.cpp core/probability_map_check.cpp
          core/stop_request.cpp core/host_port.cpp core/receiver_id.cpp
  DEPS fmt::fmt)

find_path(OPENBLAS_INCLUDE_DIR cblas.h PATHS /usr/include/x86_64-linux-gnu/openblas-openmp
          /usr/include/openblas NO_DEFAULT_PATH REQUIRED)
# OpenBLAS is opened on the first matrix product (dsp/gemm.cpp), not linked: loading it costs
# every process 2.3 ms (it brings libgfortran and libquadmath), and most commands never multiply
# matrices. The OpenMP build's library beside the headers above is the one opened (by its full
# path, whatever Debian's alternatives select), its soname where that file is missing.
find_library(OPENBLAS_LIBRARY NAMES libopenblas.so.0 openblas PATHS /usr/lib/x86_64-linux-gnu/openblas-openmp
             NO_DEFAULT_PATH)
if(NOT OPENBLAS_LIBRARY)
  find_library(OPENBLAS_LIBRARY openblas REQUIRED)
endif()

find_package(OpenMP REQUIRED)
# FFTW's thread-safe planner (fftwf_make_planner_thread_safe) lives in its threads library.
find_library(FFTW3F_THREADS_LIBRARY fftw3f_threads REQUIRED)
csipos_add_module(dsp
  SOURCES dsp/dft_fftw.cpp dsp/dft_reference.cpp dsp/complex_matrix.cpp dsp/snr_estimate.cpp
          dsp/gemm.cpp dsp/partial_dft_inverse.cpp
  DEPS csipos::core
  PRIVATE_DEPS ${FFTW3F_THREADS_LIBRARY} PkgConfig::FFTW3F Eigen3::Eigen OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
target_include_directories(csipos_dsp PRIVATE ${OPENBLAS_INCLUDE_DIR})
target_compile_definitions(csipos_dsp PRIVATE CSIPOS_OPENBLAS_PATH="${OPENBLAS_LIBRARY}"
                                              CSIPOS_OPENBLAS_SONAME="libopenblas.so.0")

add_subdirectory(io)
add_subdirectory(capture)
add_subdirectory(sim)
add_subdirectory(features)
add_subdirectory(grid)
add_subdirectory(fusion)
add_subdirectory(pipeline)
add_subdirectory(eval)
add_subdirectory(live)
add_subdirectory(nn)
add_subdirectory(model)
if(CSIPOS_WITH_TORCH)
  add_subdirectory(experiment)
endif()
