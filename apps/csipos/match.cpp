// SPDX-License-Identifier: MIT
// csipos match --in a.h5 --in b.h5 [...] [--max-dist-m 0.03] --out ds.h5
#include "commands.h"
#include "field_options.h"
#include "csipos/io/output_path.h"
#include "csipos/core/error.h"
#include "csipos/capture/match.h"

#include <fmt/format.h>

namespace csipos::app {

void add_match_command(CLI::App& app) {
  struct options {
    std::vector<std::string> inputs;
    std::string out;
    double max_dist_m = 0.03;
  };
  auto o = std::make_shared<options>();
  auto* cmd = add_sibling_subcommand(app, "match");
  cmd->add_option("--in", o->inputs, "per-AP dataset (repeat; the first is the reference)")->required();
  cmd->add_option("--max-dist-m", o->max_dist_m, "largest ground-truth distance of a pair [m]")
      ->capture_default_str()
      ->check(range_check({.min = 0.0, .min_open = true}));
  cmd->add_option("--out", o->out, "dataset to write")->required();
  cmd->callback([o] {
    if (o->inputs.size() < 2) usage("--in: give at least two datasets (--in a.h5 --in b.h5), got {}", o->inputs.size());
    std::vector<std::filesystem::path> in(o->inputs.begin(), o->inputs.end());
    io::check_output_path(o->out, in, io::output_kind::dataset);
    const auto r = capture::match_datasets(in, o->out, o->max_dist_m);
    for (std::size_t k = 0; k < in.size(); ++k) {
      fmt::print("'{}': {} rows, {} matched, {} dropped\n", o->inputs[k], r.rows_in[k], r.rows_out, r.rows_in[k] - r.rows_out);
    }
    fmt::print("wrote '{}': {} rows; pair distance mean {:.2f} cm, max {:.2f} cm (limit {:.2f} cm)\n", o->out, r.rows_out,
               100 * r.mean_distance_m, 100 * r.max_distance_m, 100 * o->max_dist_m);
  });
}

}  // namespace csipos::app
