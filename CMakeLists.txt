# SPDX-License-Identifier: MIT
# csipos: CSI-based indoor positioning with probability fusion.
cmake_minimum_required(VERSION 3.25)
project(csipos VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" csipos_is_top_level)
option(CSIPOS_WERROR "Treat warnings as errors" OFF)
option(CSIPOS_BUILD_TESTS "Build the unit and integration tests" ${csipos_is_top_level})
option(CSIPOS_BUILD_BENCH "Build the benchmarks" ${csipos_is_top_level})
option(CSIPOS_BUILD_APPS "Build the csipos command-line tool" ON)
set(CSIPOS_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address;undefined")
option(CSIPOS_WITH_TORCH "Build the LibTorch modules (nn) and what needs them" ON)
option(CSIPOS_BUILD_FUZZERS "Build the libFuzzer targets (clang; see scripts/fuzz.sh)" OFF)
option(CSIPOS_WITH_PYTHON "Build the Python module (pybind11, for /usr/bin/python3; skipped when pybind11 is missing)" ON)
# The real reference captures some tests compare against (not part of the repository); tests
# that need them are skipped, with the reason printed, when the directory does not exist.
set(CSIPOS_FIXTURES_DIR "${PROJECT_SOURCE_DIR}/../shared/fixtures" CACHE PATH
    "Directory of the reference captures (nexmon/, intel5300/) used by the importer tests")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(csipos_helpers)

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian's shared libhdf5 needs libcurl (for its S3 driver), and libcurl brings 35 more
# libraries that every process start maps and relocates. The static archive pulls the driver in
# only when it is used, and csipos never uses it.
option(CSIPOS_STATIC_HDF5 "link HDF5 statically (drops libcurl's libraries from every start)" ON)
if(CSIPOS_STATIC_HDF5)
  set(HDF5_USE_STATIC_LIBRARIES ON)
endif()
find_package(HDF5 REQUIRED COMPONENTS C CXX)
if(CSIPOS_STATIC_HDF5)
  find_package(ZLIB REQUIRED)
  find_library(CSIPOS_SZ_LIBRARY sz REQUIRED)
  # Static archives resolve left to right: the C++ wrapper needs the C library after it, and the
  # C library needs zlib and szip after it.
  set_property(TARGET hdf5::hdf5 APPEND PROPERTY INTERFACE_LINK_LIBRARIES ZLIB::ZLIB ${CSIPOS_SZ_LIBRARY} ${CMAKE_DL_LIBS} m)
  if(TARGET hdf5::hdf5_cpp)
    set_property(TARGET hdf5::hdf5_cpp APPEND PROPERTY INTERFACE_LINK_LIBRARIES hdf5::hdf5)
  endif()
endif()
# csipos::hdf5, the HDF5 that csipos_io's users link: the libraries found above, except for a
# target with the property CSIPOS_SHARED_HDF5 set (the Python module). A shared object cannot
# take Debian's static archives (they are not position-independent), and a Python process is
# better off with the shared libhdf5_serial that h5py loads too: one HDF5 library, one set of
# open files and locks, in the process.
add_library(csipos_hdf5 INTERFACE)
add_library(csipos::hdf5 ALIAS csipos_hdf5)
if(CSIPOS_STATIC_HDF5)
  find_library(CSIPOS_HDF5_SHARED_C NAMES libhdf5_serial.so libhdf5.so REQUIRED)
  find_library(CSIPOS_HDF5_SHARED_CXX NAMES libhdf5_serial_cpp.so libhdf5_cpp.so REQUIRED)
  set(csipos_wants_shared_hdf5 "$<BOOL:$<TARGET_PROPERTY:CSIPOS_SHARED_HDF5>>")
  target_link_libraries(csipos_hdf5 INTERFACE
                        "$<${csipos_wants_shared_hdf5}:${CSIPOS_HDF5_SHARED_CXX}>" "$<${csipos_wants_shared_hdf5}:${CSIPOS_HDF5_SHARED_C}>"
                        "$<$<NOT:${csipos_wants_shared_hdf5}>:hdf5::hdf5_cpp>" "$<$<NOT:${csipos_wants_shared_hdf5}>:hdf5::hdf5>")
else()
  target_link_libraries(csipos_hdf5 INTERFACE hdf5::hdf5_cpp hdf5::hdf5)
endif()
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(src)
if(CSIPOS_BUILD_APPS)
  add_subdirectory(apps/csipos)
endif()
csipos_write_floor_table(csipos csipos-batch csipos-model csipos-capture csipos-agent csipos-live)
if(CSIPOS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
# After enable_testing(): the module registers its pytest run.
if(CSIPOS_WITH_PYTHON)
  # Debian's interpreter (python3-numpy, python3-h5py, python3-pytest), not whatever python3 the
  # PATH finds first.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  # Python's headers first, without REQUIRED: pybind11's config requires them and would fail the
  # configure where python3-dev is missing, instead of leaving the module out.
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    find_package(pybind11 2.10 CONFIG QUIET)
  endif()
  if(CSIPOS_SANITIZE)
    # An instrumented module cannot be imported by an uninstrumented /usr/bin/python3.
    message(STATUS "csipos: the Python module is skipped in a sanitizer build")
    set(CSIPOS_WITH_PYTHON OFF)
  elseif(Python_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "csipos: the Python module is skipped: python3-dev or pybind11-dev is missing (scripts/setup.sh installs both)")
    set(CSIPOS_WITH_PYTHON OFF)
  endif()
endif()
if(CSIPOS_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(CSIPOS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
