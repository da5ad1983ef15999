# SPDX-License-Identifier: MIT
# The live system's pieces that are plain data and arithmetic: the report wire format, the
# aligner, the fusion of a packet's reports (fusion::fuse). Torch-free; MQTT and HTTP apart.
csipos_add_module(live
  SOURCES report_message.cpp report_aligner.cpp position_fix.cpp fusion_service.cpp
  DEPS csipos::core csipos::fusion
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# The MQTT client apart, so the pieces above need no network library.
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
csipos_add_module(live_mqtt
  SOURCES mqtt_client.cpp
  DEPS csipos::core
  PRIVATE_DEPS PkgConfig::MOSQUITTO)

# The live map page's HTTP server apart too (cpp-httplib).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
csipos_add_module(live_http
  SOURCES map_server.cpp bounded_http_server.cpp map_page.cpp
  DEPS csipos::core
  PRIVATE_DEPS PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

# The AP agent apart: it runs the AP's networks (model, Torch-free) on its frames (capture).
csipos_add_module(live_agent
  SOURCES agent.cpp
  DEPS csipos::live csipos::model csipos::capture
  PRIVATE_DEPS csipos::eval csipos::io)
