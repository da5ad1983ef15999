# SPDX-License-Identifier: MIT
# The live system's pieces that are plain data (issue 15): the report wire format. Torch-free.
csipos_add_module(live
  SOURCES report_message.cpp
  DEPS csipos::core)
