# SPDX-License-Identifier: MIT
add_subdirectory(unit)
add_subdirectory(integration)
