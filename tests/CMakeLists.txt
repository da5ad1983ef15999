# SPDX-License-Identifier: MIT
if(NOT IS_DIRECTORY "${CSIPOS_FIXTURES_DIR}")
  message(NOTICE "csipos: no reference captures at ${CSIPOS_FIXTURES_DIR}: the fixture tests "
                 "(the *_fixture cases of test_capture, and cli_import_match) will be skipped; set -DCSIPOS_FIXTURES_DIR=DIR")
endif()
add_subdirectory(unit)
add_subdirectory(integration)
# The floor table of docs/architecture.md against what the build links (csipos-floors.txt).
add_test(NAME architecture_floors
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/architecture_floors_test.py
                 ${PROJECT_SOURCE_DIR}/docs/architecture.md ${PROJECT_BINARY_DIR}/csipos-floors.txt)
set_tests_properties(architecture_floors PROPERTIES LABELS "docs" TIMEOUT 60)
