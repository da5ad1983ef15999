# SPDX-License-Identifier: MIT
# The Python module `csipos` (issue 16): the C++ kernels with NumPy arrays in and out, built with
# pybind11 for Debian's /usr/bin/python3 into <build>/python (PYTHONPATH=<build>/python).
# The modules it links are compiled position-independent, as a shared object needs.
pybind11_add_module(csipos_python MODULE NO_EXTRAS src/module.cpp src/features.cpp src/fusion.cpp src/grid.cpp src/metrics.cpp src/simulate.cpp src/capture.cpp)
set_target_properties(csipos_python PROPERTIES OUTPUT_NAME csipos LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(csipos_python PRIVATE csipos::features csipos::fusion csipos::grid csipos::eval csipos::pipeline)
target_include_directories(csipos_python PRIVATE ${PROJECT_SOURCE_DIR}/python/src)
csipos_target_defaults(csipos_python)
# The static libraries' symbols (fmt's, HDF5's if linked) stay inside the module.
target_link_options(csipos_python PRIVATE -Wl,--exclude-libs,ALL)
# The floors the module links are compiled position-independent (the command line's copies too:
# one build of each library). -fno-semantic-interposition keeps the calls inside a library
# direct and inlinable, as without -fPIC: nothing interposes csipos's own functions.
foreach(module csipos_core csipos_dsp csipos_features csipos_grid csipos_fusion csipos_eval csipos_io csipos_sim csipos_pipeline)
  set_target_properties(${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${module} PRIVATE -fno-semantic-interposition)
endforeach()
# The type stubs are copied beside the module, so that editors and notebooks complete its names
# with their shapes and units.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/csipos.pyi ${CMAKE_BINARY_DIR}/python/csipos.pyi COPYONLY)

if(CSIPOS_BUILD_TESTS AND CSIPOS_BUILD_APPS)
  # pytest against the command line's own output on the same rows (python/tests).
  add_test(NAME python_bindings
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run.py ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_bindings PROPERTIES LABELS "python;integration" TIMEOUT 600 SKIP_RETURN_CODE 77
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CSIPOS_CLI=$<TARGET_FILE:csipos>")
endif()
