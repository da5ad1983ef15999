// SPDX-License-Identifier: MIT
// csipos upgrade-model --in OLD.ckpt --out NEW.ckpt
// A checkpoint of an earlier csipos (a bare LibTorch archive) rewritten in today's format: the
// same network, metadata and training report, plus the Torch-free inference form the agent
// reads (io/checkpoint_file.h). The input is never overwritten.
#include "commands.h"
#include "csipos/io/output_path.h"
#include "csipos/model/checkpoint.h"

#include <fmt/format.h>

namespace csipos::app {

void add_upgrade_model_command(CLI::App& app) {
  struct options {
    std::string in, out;
  };
  auto o = std::make_shared<options>();
  auto* cmd = add_sibling_subcommand(app, "upgrade-model");
  cmd->add_option("--in", o->in, "the checkpoint to read")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "the checkpoint to write (not --in)")->required();
  cmd->callback([o] {
    const std::vector<std::filesystem::path> inputs{o->in};
    io::check_output_path(o->out, inputs, io::output_kind::model);
    const auto m = model::load_model(o->in);
    model::save_model(m, o->out);
    fmt::print("wrote '{}': the network of '{}' with its inference form ({} features, {} outputs)\n", o->out, o->in,
               m.model.num_features(), m.model.num_outputs());
  });
}

}  // namespace csipos::app
