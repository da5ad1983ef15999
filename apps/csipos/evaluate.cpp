// SPDX-License-Identifier: MIT
// csipos evaluate --pred pred.h5 --truth test.h5 [--json out.json]
#include "commands.h"
#include "field_options.h"
#include "provenance.h"
#include "csipos/core/error.h"
#include "csipos/eval/coverage_json.h"
#include "csipos/eval/metrics.h"
#include "csipos/io/dataset.h"
#include "csipos/io/output_path.h"
#include "csipos/io/text_file.h"
#include "csipos/io/prediction_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <optional>

namespace csipos::app {

void add_evaluate_command(CLI::App& app) {
  struct options {
    std::string pred, truth, json;
    bool allow_mismatch = false;
  };
  auto o = std::make_shared<options>();
  auto* cmd = app.add_subcommand("evaluate", "distance errors of predictions against ground truth");
  cmd->add_option("--pred", o->pred, "predictions file")->required();
  cmd->add_option("--truth", o->truth, "the dataset the predictions are for")->required();
  cmd->add_option("--json", o->json, "also write the summary as JSON")
      ->check(output_file_name());
  cmd->add_flag("--allow-mismatch", o->allow_mismatch,
                "evaluate even when the predictions were made on another dataset than --truth");
  cmd->callback([o] {
    if (!o->json.empty()) {
      const std::filesystem::path inputs[] = {o->pred, o->truth};
      io::check_output_path(o->json, inputs, io::output_kind::evaluation_json);
    }
    const auto p = io::read_prediction_file(o->pred);
    const io::dataset_reader truth(o->truth);
    check_same_source(p, o->pred, truth, o->allow_mismatch);
    if (p.num_rows == 0) raise("'{}' has no predictions to evaluate (0 rows)", o->pred);
    if (truth.header().num_dims != p.num_dims) {
      raise("'{}' has {}-D predictions, '{}' {}-D positions", o->pred, p.num_dims, o->truth, truth.header().num_dims);
    }
    const auto all = truth.read_positions();
    const auto d = static_cast<std::size_t>(p.num_dims);
    std::vector<double> matched(p.num_rows * d);
    for (std::size_t i = 0; i < p.num_rows; ++i) {
      const auto row = p.source_rows[i];
      if (row < 0 || static_cast<std::size_t>(row) >= truth.num_samples()) {
        raise("'{}' row {} refers to row {} of '{}', which has {} rows", o->pred, i, row, o->truth, truth.num_samples());
      }
      std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(row * d), d, matched.begin() + static_cast<std::ptrdiff_t>(i * d));
    }
    for (std::size_t i = 0; i < p.positions_est.size(); ++i) {
      if (!std::isfinite(p.positions_est[i])) raise("'{}' row {} has a non-finite position", o->pred, i / d);
    }
    const auto errors = eval::distance_errors(p.positions_est, matched, p.num_dims);
    const auto s = eval::summarise(errors);
    fmt::print("{}: n = {}  mean {:.2f} cm  median {:.2f} cm  95th percentile {:.2f} cm\n",
               p.method.empty() ? o->pred : p.method, s.n, 100 * s.mean_m, 100 * s.median_m, 100 * s.p95_m);
    // The covariance the predictions state (per axis), against the errors it should describe.
    std::optional<eval::coverage_summary> c;
    if (!p.variance.empty()) {
      if (const auto bad = eval::first_invalid_variance(p.variance)) {
        raise("'{}' row {} has variance {} on axis {}; a variance is finite and >= 0", o->pred, *bad / d, p.variance[*bad],
              *bad % d);
      }
      c = eval::summarise_coverage(p.positions_est, matched, p.variance, p.num_dims);
      fmt::print("covariance: the 50 / 90 / 95 % ellipses hold {:.1f} / {:.1f} / {:.1f} % of the true positions; mean "
                 "log-likelihood {:.2f}; median 95 % ellipse {} {:.1f} cm{}\n",
                 100 * c->covered[0], 100 * c->covered[1], 100 * c->covered[2], c->mean_log_likelihood,
                 p.num_dims == 2 ? "area" : "volume", p.num_dims == 2 ? 1e4 * c->median_area_95 : 1e6 * c->median_area_95,
                 p.num_dims == 2 ? "²" : "³");
    }
    if (!o->json.empty()) {
      nlohmann::ordered_json j = {{"n", s.n}, {"mean_m", s.mean_m}, {"median_m", s.median_m},
                                  {"p95_m", s.p95_m}, {"method", p.method}, {"pred", o->pred},
                                  {"truth", o->truth}};
      if (c) {
        j["coverage"] = eval::coverage_json(*c);
      }
      io::write_text_file(o->json, j.dump(2) + "\n");
    }
  });
}

}  // namespace csipos::app
