// SPDX-License-Identifier: MIT
// csipos-capture: the commands that read or write real captures (import, match, export-nexmon),
// the only ones that use libpcap (opened on the first pcap read). Users run them as `csipos
// import ...`; the launcher (launcher.cpp) starts this executable with the same arguments.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_import_command(app);
  csipos::app::add_match_command(app);
  csipos::app::add_export_nexmon_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
