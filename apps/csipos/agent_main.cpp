// SPDX-License-Identifier: MIT
// csipos-agent: the AP agent, the process that runs beside an AP (often on a small board) and
// restarts with it. It links MQTT and the Torch-free networks and nothing else heavy: no
// LibTorch (it reads its networks' inference form from their checkpoints) and no HTTP or
// OpenSSL (the map page is the fusion service's). Each library it maps costs its start-up page
// faults (docs/architecture.md). Users run it as `csipos agent ...`; the launcher (launcher.cpp)
// starts this executable with the same arguments.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_agent_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
