# SPDX-License-Identifier: MIT
# Shared build settings for csipos targets.

# Warnings and sanitizers every csipos target gets.
function(csipos_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(CSIPOS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CSIPOS_SANITIZE)
    string(REPLACE ";" "," san "${CSIPOS_SANITIZE}")
    target_compile_options(${target} PRIVATE -fsanitize=${san} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${san})
  endif()
endfunction()

# csipos_add_module(NAME SOURCES ... DEPS ... PRIVATE_DEPS ...)
# A module is one static library csipos_<name> with the alias csipos::<name>; its DEPS are its
# dependency contract (DESIGN.md section 1).
function(csipos_add_module name)
  cmake_parse_arguments(arg "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(csipos_${name} STATIC ${arg_SOURCES})
  add_library(csipos::${name} ALIAS csipos_${name})
  target_include_directories(csipos_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(csipos_${name} PUBLIC ${arg_DEPS} PRIVATE ${arg_PRIVATE_DEPS})
  csipos_target_defaults(csipos_${name})
  set_property(GLOBAL APPEND PROPERTY CSIPOS_MODULES ${name})
endfunction()

# Writes <build>/csipos-floors.txt: each module's and executable's direct link libraries as the
# build has them (LINK_LIBRARIES, public and private), one "name: a;b;c" line each, and the
# table's rows this configuration leaves out ("not built: ..."). A test compares it with the
# floor table of docs/architecture.md.
function(csipos_write_floor_table)
  get_property(modules GLOBAL PROPERTY CSIPOS_MODULES)
  set(lines "")
  foreach(m IN LISTS modules)
    string(APPEND lines "${m}: $<JOIN:$<TARGET_PROPERTY:csipos_${m},LINK_LIBRARIES>,;>\n")
  endforeach()
  foreach(exe IN ITEMS ${ARGN})
    if(TARGET ${exe})
      string(APPEND lines "${exe}: $<JOIN:$<TARGET_PROPERTY:${exe},LINK_LIBRARIES>,;>\n")
    endif()
  endforeach()
  if(NOT CSIPOS_WITH_TORCH)  # the table's LibTorch rows are expected to be missing
    string(APPEND lines "not built: nn_torch;model_torch;experiment;csipos-model\n")
  endif()
  file(GENERATE OUTPUT "${PROJECT_BINARY_DIR}/csipos-floors.txt" CONTENT "${lines}")
endfunction()

# csipos_add_test(NAME SOURCES ... DEPS ... LABELS ...)
# One gtest executable registered with ctest; LABELS (usually the module) let
# `ctest -L features` run a single module.
function(csipos_add_test name)
  cmake_parse_arguments(arg "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    CSIPOS_FIXTURES_DIR="${CSIPOS_FIXTURES_DIR}")
  csipos_target_defaults(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${arg_LABELS}" TIMEOUT 600)
endfunction()
