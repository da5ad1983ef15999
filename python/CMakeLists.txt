# SPDX-License-Identifier: MIT
# The Python package `csipos`: the C++ kernels with NumPy arrays in and out, built with
# pybind11 for Debian's /usr/bin/python3 into <build>/python/csipos (PYTHONPATH=<build>/python):
#   csipos/__init__.py   brings _core's names into `csipos`, loads _model on first use
#   csipos/_core...so    everything but trained networks; no LibTorch
#   csipos/_model...so   Model and Locator: the checkpoints' inference form, no LibTorch either
# `cmake --install <build> --component python` puts the package where /usr/bin/python3 finds it
# (CSIPOS_PYTHON_INSTALL_DIR under the install prefix; /usr/local by default).
set(package_dir ${CMAKE_BINARY_DIR}/python/csipos)
set(CSIPOS_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where `cmake --install --component python` puts the csipos package, relative to the install prefix")

# The floors the modules link are compiled position-independent (the command line's copies too:
# one build of each library). -fno-semantic-interposition keeps the calls inside a library
# direct and inlinable, as without -fPIC: nothing interposes csipos's own functions.
set(pic_modules csipos_core csipos_dsp csipos_features csipos_grid csipos_fusion csipos_eval csipos_io csipos_capture csipos_sim csipos_pipeline
                csipos_nn csipos_model)
if(CSIPOS_WITH_TORCH)
  list(APPEND pic_modules csipos_nn_torch csipos_model_torch)
endif()
foreach(module ${pic_modules})
  set_target_properties(${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${module} PRIVATE -fno-semantic-interposition)
endforeach()

# One extension module: its csipos libraries, the shared HDF5 (csipos::hdf5 in the top-level
# CMakeLists.txt), the static libraries' symbols (fmt's) kept inside it.
function(csipos_python_module target name)
  pybind11_add_module(${target} MODULE NO_EXTRAS ${ARGN})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name} LIBRARY_OUTPUT_DIRECTORY ${package_dir} CSIPOS_SHARED_HDF5 ON)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/python/src)
  csipos_target_defaults(${target})
  target_link_options(${target} PRIVATE -Wl,--exclude-libs,ALL)
  install(TARGETS ${target} LIBRARY DESTINATION ${CSIPOS_PYTHON_INSTALL_DIR}/csipos COMPONENT python)
endfunction()

csipos_python_module(csipos_python _core src/module.cpp src/rows.cpp src/dataset.cpp src/features.cpp src/fusion.cpp src/grid.cpp
                     src/metrics.cpp src/simulate.cpp src/capture.cpp)
target_link_libraries(csipos_python PRIVATE csipos::features csipos::fusion csipos::grid csipos::eval csipos::pipeline csipos::capture csipos::io)
csipos_python_module(csipos_python_model _model src/model.cpp src/rows.cpp)
target_link_libraries(csipos_python_model PRIVATE csipos::model csipos::fusion csipos::io nlohmann_json::nlohmann_json)

# The package's Python files are copied beside the extension modules, so that <build>/python is
# an importable package: __init__.py, the type stubs (__init__.pyi, from which editors and
# notebooks learn every name's array shapes and units) and the py.typed marker that tells type
# checkers to read them.
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/csipos/${file} ${package_dir}/${file} COPYONLY)
  install(FILES ${package_dir}/${file} DESTINATION ${CSIPOS_PYTHON_INSTALL_DIR}/csipos COMPONENT python)
endforeach()

if(CSIPOS_BUILD_TESTS AND CSIPOS_BUILD_APPS)
  # pytest against the command line's own output on the same rows (python/tests).
  add_test(NAME python_bindings
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run.py ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_bindings PROPERTIES LABELS "python;integration" TIMEOUT 600 SKIP_RETURN_CODE 77
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CSIPOS_CLI=$<TARGET_FILE:csipos>;CSIPOS_FIXTURES_DIR=${CSIPOS_FIXTURES_DIR}")
endif()
