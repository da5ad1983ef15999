// SPDX-License-Identifier: MIT
// csipos-live: the central processor of the live system (fusion-service), the one command that
// needs HTTP for its map page (cpp-httplib and its OpenSSL) beside MQTT. It runs without
// LibTorch. Users run it as `csipos fusion-service ...`; the launcher (launcher.cpp) starts this
// executable with the same arguments.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_fusion_service_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
