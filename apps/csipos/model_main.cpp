// SPDX-License-Identifier: MIT
// csipos-model: the commands that train or run a LibTorch model (train, predict, experiment,
// upgrade-model). Users run them as `csipos train ...`; the launcher (launcher.cpp) starts this
// executable with the same arguments.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_train_command(app);
  csipos::app::add_predict_command(app);
  csipos::app::add_experiment_command(app);
  csipos::app::add_upgrade_model_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
