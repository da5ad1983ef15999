# SPDX-License-Identifier: MIT
find_package(CGAL REQUIRED)
csipos_add_module(grid
  SOURCES grid.cpp grid_fingerprint.cpp refine.cpp targets.cpp
  DEPS csipos::core
  PRIVATE_DEPS CGAL::CGAL)
