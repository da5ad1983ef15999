// SPDX-License-Identifier: MIT
// csipos-live: the live system, the only commands that need MQTT and HTTP (libmosquitto,
// cpp-httplib and its OpenSSL): the AP agent and the central processor (fusion-service). Both
// run without LibTorch: the agent reads its networks' inference form from their checkpoints.
// Users run them as `csipos agent ...`; the front end (main.cpp) starts this executable with
// the same arguments.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_agent_command(app);
  csipos::app::add_fusion_service_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
