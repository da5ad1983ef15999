# SPDX-License-Identifier: MIT
if(NOT IS_DIRECTORY "${CSIPOS_FIXTURES_DIR}")
  message(NOTICE "csipos: no reference captures at ${CSIPOS_FIXTURES_DIR}: the fixture tests "
                 "(six test_capture cases, cli_import_match) will be skipped; set -DCSIPOS_FIXTURES_DIR=DIR")
endif()
add_subdirectory(unit)
add_subdirectory(integration)
