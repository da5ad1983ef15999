// SPDX-License-Identifier: MIT
#include "csipos/experiment/report.h"

#include "csipos/eval/coverage_json.h"
#include "csipos/experiment/campaign_study.h"
#include "csipos/experiment/paper_figures.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/core/partial_files.h"
#include "csipos/io/text_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace csipos::experiment {

namespace {

std::vector<const method_result*> methods_of(const experiment_report& r, suite in_suite) {
  std::vector<const method_result*> out;
  for (const auto& m : r.methods) {
    if (m.method.suite == in_suite) out.push_back(&m);
  }
  return out;
}

// Curves in the plot of the rows beyond the paper: its best few by mean, legible at a glance.
constexpr std::size_t max_beyond_curves = 6;

std::string slug(const std::string& s) {
  std::string out;
  for (const char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '-';
  return out;
}

// gnuplot string literal: double quotes, backslash and quote escaped.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// A shell word: single quotes, each ' written as '\''.
std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

namespace {

nlohmann::ordered_json coverage_json(const std::optional<eval::coverage_summary>& c) {
  return c ? eval::coverage_json(*c) : nlohmann::ordered_json();
}

// The row's calibration and what calibrating moved: null parts where they do not apply.
nlohmann::ordered_json calibration_json(const method_result& m) {
  nlohmann::ordered_json j;
  j["variance_scale"] = m.calibration.variance_scale;
  j["num_rows"] = m.calibration.num_rows;
  j["level_scales"] = m.calibration.level_scales;
  j["raw_coverage"] = coverage_json(m.raw_coverage);
  j["gaussian_coverage"] = coverage_json(m.gaussian_coverage);
  if (m.raw_input_summary) {
    j["raw_input_mean_m"] = m.raw_input_summary->mean_m;
    j["raw_input_p95_m"] = m.raw_input_summary->p95_m;
    j["difference_se_m"] = m.raw_input_difference_se_m;
  } else {
    j["raw_input_mean_m"] = nullptr;
  }
  return j;
}

}  // namespace

std::string results_json(const experiment_report& r) {
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario;
  j["n_train"] = r.num_train;
  j["n_test"] = r.num_test;
  j["n_held_back"] = r.num_held_back;
  j["train_survey_s"] = std::isfinite(r.train_survey_s) ? nlohmann::ordered_json(r.train_survey_s) : nlohmann::ordered_json();
  json_field_writer network_writer(j["network"]);
  visit_fields(network_writer, r.network);
  json_field_writer training_writer(j["training"]);
  visit_fields(training_writer, r.training);
  j["precision"] = nn::to_string(r.precision);
  j["grid"] = r.grid;
  auto methods = nlohmann::ordered_json::array();
  for (const auto& m : r.methods) {
    methods.push_back({{"name", m.name},
                       {"mean_m", m.summary.mean_m},
                       {"median_m", m.summary.median_m},
                       {"p95_m", m.summary.p95_m},
                       {"transfer_reals", m.transfer_reals},
                       {"train_s", m.train_s},
                       {"infer_us_per_sample", m.infer_us_per_sample},
                       {"suite", to_string(m.method.suite)},
                       {"features", m.features},
                       {"n", m.summary.n},
                       {"extra", m.extra},
                       {"coverage", coverage_json(m.coverage)},
                       {"calibration", calibration_json(m)}});
  }
  j["methods"] = methods;
  auto suites = nlohmann::ordered_json::array();
  for (const auto s : r.suites) suites.push_back(to_string(s));
  j["suites"] = suites;
  j["train_file"] = r.train_file;
  j["test_file"] = r.test_file;
  j["train_fingerprint"] = r.train_fingerprint;
  j["test_fingerprint"] = r.test_fingerprint;
  j["elapsed_s"] = r.elapsed_s;
  return j.dump(2) + "\n";
}

namespace {

// "about 2.4 h" / "40 min" / "35 s": a survey's length as a reader thinks of it.
std::string duration_text(double s) {
  if (s >= 5400) return fmt::format("{:.1f} h", s / 3600);
  if (s >= 90) return fmt::format("{:.0f} min", s / 60);
  return fmt::format("{:.0f} s", s);
}

// "64,000": counts of rows as the docs write them.
std::string count_text(double n) {
  auto digits = fmt::format("{:.0f}", n);
  for (auto i = static_cast<std::ptrdiff_t>(digits.size()) - 3; i > 0; i -= 3) digits.insert(static_cast<std::size_t>(i), ",");
  return digits;
}

std::string widths_text(const std::vector<int>& hidden) { return fmt::format("{}", fmt::join(hidden, "-")); }

// The campaign-length item: this run's campaign, then what the repository's study of this room
// measured for longer ones, and the campaign the paper's method would need (extrapolated).
std::string campaign_item(const experiment_report& r, const std::vector<const method_result*>& rows) {
  std::string md = fmt::format("- *Campaign length.* Each network here trained on {} rows",
                               count_text(static_cast<double>(r.num_train - std::min(r.num_train, r.num_held_back))));
  if (std::isfinite(r.train_survey_s)) md += fmt::format(" of {} of survey", duration_text(r.train_survey_s));
  if (r.num_held_back > 0) md += fmt::format(" (its last {} rows held back to calibrate the covariances)", count_text(static_cast<double>(r.num_held_back)));
  md += ". The paper states no campaign size for this room (its LoS lab's survey ran over two days, §V-B) and notes that "
        "larger training sets improve accuracy, with diminishing returns (§V-A). The networks here are sample-limited";
  const auto study = campaign_study_of(r.scenario);
  if (!study) {
    return md + ": docs/accuracy.md (\"Error per second\") measures the error against campaign rows and training seconds "
                "on the simulated rooms.\n";
  }
  const bool same_recipe = study->hidden == r.network.hidden && study->epochs == r.training.epochs &&
                           study->batch_size == r.training.batch_size && study->learning_rate == r.training.learning_rate &&
                           study->precision == r.precision;
  std::vector<std::string> points;
  for (const auto& p : study->points) {
    points.push_back(fmt::format("{} rows {:.1f}{} cm ({:.0f} s)", count_text(static_cast<double>(p.rows)), p.paper_method_cm,
                                 p.invariant_cm ? fmt::format(" and {:.1f}", *p.invariant_cm) : std::string(), p.train_s));
  }
  md += fmt::format(
      ": the repository's study of this room ({}; widths {}, {} epochs, {} products{}) measured 4 NN with Gaussian conflation on the "
      "paper's features and on the offset-invariant ones, with the four networks' training seconds, at {}.",
      study->where, widths_text(study->hidden), study->epochs, nn::to_string(study->precision),
      same_recipe ? ", this run's recipe" : "; not this run's recipe",
      fmt::join(points, "; "));
  const auto* paper_method = [&]() -> const method_result* {
    for (const auto* m : rows) {
      if (m->method.what == method::kind::fused && paper_figure_of(m->method)) return m;
    }
    return nullptr;
  }();
  if (paper_method) {
    const double target_cm = 3.0 * paper_figure_of(paper_method->method)->mean_cm;
    const auto within = std::find_if(study->points.begin(), study->points.end(),
                                     [&](const campaign_point& p) { return p.paper_method_cm <= target_cm; });
    if (within != study->points.end()) {
      md += fmt::format(" The paper's method comes within 3x of the paper's figure ({:.1f} cm) at {} rows: {} of survey, "
                        "{:.0f} s of training for the four networks (measured).",
                        target_cm, count_text(static_cast<double>(within->rows)),
                        duration_text(static_cast<double>(within->rows) / study->packet_rate_hz), within->train_s);
    } else if (const auto n = rows_for(*study, target_cm)) {
      const auto& last = study->points.back();
      const double scale = *n / static_cast<double>(last.rows);
      md += fmt::format(
          " At the rate of its last doubling the paper's method would come within 3x of the paper's figure ({:.1f} cm) at "
          "about {} rows: {} of survey and about {:.0f} s of training for the four networks (extrapolated, not measured).",
          target_cm, count_text(std::round(*n / 1000) * 1000), duration_text(*n / study->packet_rate_hz), last.train_s * scale);
    } else {
      md += fmt::format(" The paper's method did not improve over the study's last doubling: no campaign length reaches {:.1f} cm "
                        "on these features.",
                        target_cm);
    }
  }
  return md + "\n";
}

// Whether each method's stated covariance describes its errors: the share of true positions in
// its nominal ellipses with the raw covariance and with the calibrated one, the calibration's
// scale, the log-likelihood and sharpness of the calibrated one (eval/coverage.h,
// eval/variance_calibration.h); then, for the rows whose positions weigh the covariances, the
// errors with raw covariances in beside the calibrated ones.
std::string coverage_table(const std::vector<const method_result*>& rows, int num_dims) {
  std::string md;
  const auto shares = [](const std::optional<eval::coverage_summary>& c) {
    return c ? fmt::format("{:.1f} / {:.1f} / {:.1f}", 100 * c->covered[0], 100 * c->covered[1], 100 * c->covered[2])
             : std::string("-");
  };
  for (const auto* m : rows) {
    if (!m->coverage) continue;
    const auto& c = *m->coverage;
    md += fmt::format("| {}{} | {} | {} | {} | {} | {} | {:.1f} |\n", m->name, m->extra ? " *" : "", shares(m->raw_coverage),
                      m->calibration.fitted() ? fmt::format("{:.3g}", m->calibration.variance_scale) : std::string("-"),
                      m->gaussian_coverage ? shares(m->gaussian_coverage) : shares(m->coverage), shares(m->coverage),
                      fmt::format("{:.2f}", c.mean_log_likelihood),
                      num_dims == 2 ? 1e4 * c.median_area_95 : 1e6 * c.median_area_95);
  }
  if (md.empty()) return md;
  md = fmt::format("\n**Covariances against the errors.** The share of the true positions inside each method's nominal "
                   "50 / 90 / 95 % ellipse (a covariance that describes its errors holds 50 / 90 / 95 %): raw (the maps' own "
                   "covariances, fused as they are); the Gaussian ellipses of the calibrated covariance (each network's and each "
                   "rule's covariance times the scale fitted on the training rows every network held back, which the rules and "
                   "the tracker weigh by); and the calibrated ellipses (each level scaled by the held-back rows' own quantile; "
                   "docs/fusion.md, \"Calibrated covariances\"). Then the mean log-likelihood of the truth under the calibrated "
                   "Gaussian and the median area of the calibrated 95 % ellipse.\n\n"
                   "| method | raw: 50 / 90 / 95 % | scale | calibrated Gaussian: 50 / 90 / 95 % | calibrated ellipses: 50 / 90 / "
                   "95 % | mean log-likelihood | median 95 % ellipse [{}] |\n|---|---:|---:|---:|---:|---:|---:|\n",
                   num_dims == 2 ? "cm²" : "cm³") +
       md;
  std::string moved;
  for (const auto* m : rows) {
    if (!m->raw_input_summary) continue;
    moved += fmt::format("| {}{} | {:.2f} | {:.2f} | {:+.2f} ± {:.2f} | {:.2f} | {:.2f} |\n", m->name, m->extra ? " *" : "",
                         100 * m->raw_input_summary->mean_m, 100 * m->summary.mean_m,
                         100 * (m->summary.mean_m - m->raw_input_summary->mean_m), 100 * m->raw_input_difference_se_m,
                         100 * m->raw_input_summary->p95_m, 100 * m->summary.p95_m);
  }
  if (!moved.empty()) {
    md += "\n**Positions on calibrated covariances.** The rules that weigh each estimate by its covariance, and the tracker, "
          "with every network's raw covariance in and with the calibrated ones (the rows above), on the same networks; the "
          "difference of the mean errors with its paired standard error over the test rows.\n\n"
          "| method | raw: mean [cm] | calibrated: mean [cm] | difference [cm] | raw: p95 [cm] | calibrated: p95 [cm] |\n"
          "|---|---:|---:|---:|---:|---:|\n" +
          moved;
  }
  return md;
}

// Why this run's figures differ from the paper's, under a table that has the paper's column: each
// of the paper's rows against its figure, then what the repository measured about the gap.
std::string beside_the_paper(const experiment_report& r, const std::vector<const method_result*>& rows) {
  std::string md = "\n**Beside the paper.**";
  const method_result* best = nullptr;
  for (const auto* m : rows) {
    if (!best || m->summary.mean_m < best->summary.mean_m) best = m;
    if (const auto f = paper_figure_of(m->method)) {
      md += fmt::format(" {}: {:.1f} cm mean here, {:.1f} cm in the paper ({}; {:.1f}x).", m->name, 100 * m->summary.mean_m,
                        f->mean_cm, f->where, 100 * m->summary.mean_m / f->mean_cm);
    }
  }
  if (best) md += fmt::format(" The best row here: {}, {:.1f} cm.", best->name, 100 * best->summary.mean_m);
  md += " Why they differ, as measured in the repository:\n\n";
  md += campaign_item(r, rows);
  md += "- *The paper's features.* Its LS delay-domain autocorrelation is not invariant to fractional timing offsets, which "
        "every simulated packet carries (docs/features.md); the offset-invariant rows (*) are.\n"
        "- *The room.* The simulated one is the room the paper describes (§V-B) with channel statistics from published tables "
        "(TR 38.901, ITU-R P.2040; docs/simulator.md), people walking and the robot's antennas turning, not the paper's "
        "measured channels.\n";
  return md;
}

}  // namespace

std::string results_markdown(const experiment_report& r, const std::vector<std::string>& plots) {
  const std::string survey = std::isfinite(r.train_survey_s) ? fmt::format(", {} of survey", duration_text(r.train_survey_s)) : "";
  std::string md = fmt::format("# csipos experiment: {}\n\n{} training rows{} (`{}`), {} test rows (`{}`), "
                               "{} grid; {:.0f} s in total.\n\nEvery network: hidden widths {}{}, {} epochs, batch {} at "
                               "learning rate {:g}, {} products.\n",
                               r.scenario, r.num_train, survey, r.train_file, r.num_test, r.test_file, fmt::join(r.grid, " x "),
                               r.elapsed_s, widths_text(r.network.hidden),
                               r.network.hidden == nn::network_config{}.hidden
                                   ? " (csipos train's default)"
                                   : fmt::format(" (csipos train's default: {})", widths_text(nn::network_config{}.hidden)),
                               r.training.epochs, r.training.batch_size, r.training.learning_rate, nn::to_string(r.precision));
  for (const auto in_suite : r.suites) {
    const auto rows = methods_of(r, in_suite);
    const bool with_paper = std::any_of(rows.begin(), rows.end(), [](const auto* m) { return paper_figure_of(m->method).has_value(); });
    md += fmt::format("\n## {}\n\n| method | features | mean [cm] | median [cm] | p95 [cm] |{} reals sent | train [s] | "
                      "infer [us/sample] |\n|---|---|---:|---:|---:|{}---:|---:|---:|\n",
                      to_string(in_suite), with_paper ? " the paper: mean [cm] |" : "", with_paper ? "---:|" : "");
    for (const auto* m : rows) {
      std::string paper;
      if (with_paper) {
        const auto f = paper_figure_of(m->method);
        paper = f ? fmt::format(" {:.1f} |", f->mean_cm) : " |";
      }
      md += fmt::format("| {}{} | {} | {:.2f} | {:.2f} | {:.2f} |{} {} | {:.1f} | {:.0f} |\n", m->name, m->extra ? " *" : "",
                        m->features, 100 * m->summary.mean_m, 100 * m->summary.median_m, 100 * m->summary.p95_m, paper,
                        m->transfer_reals, m->train_s, m->infer_us_per_sample);
    }
    bool any_extra = false;
    for (const auto* m : rows) any_extra = any_extra || m->extra;
    if (any_extra) {
      md += "\n\\* beyond the paper: the offset-invariant features (autocorr-freq), or a fusion rule the paper does not "
            "have (tempered or refined conflation, full-covariance Gaussian conflation).\n";
    }
    md += coverage_table(rows, r.num_dims);
    if (with_paper) md += beside_the_paper(r, rows);
    // This suite's plots only: "multi-antenna" is also the tail of "multi-point-multi-antenna".
    const auto own = slug(to_string(in_suite)) + ".png";
    for (const auto& p : plots) {
      for (const char* kind : {"plots/bars-", "plots/cdf-", "plots/cdf-beyond-", "plots/reliability-", "plots/scatter-", "plots/maps-"}) {
        if (p == kind + own) md += fmt::format("\n![{}]({})\n", p, p);
      }
      if (in_suite == suite::grid_sweep && p == "plots/grid-size.png") md += fmt::format("\n![{}]({})\n", p, p);
    }
  }
  return md;
}

std::vector<std::string> write_plots(const experiment_report& r, const std::filesystem::path& dir, std::string& why_not,
                                     const plot_options& options) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    why_not = "gnuplot is not installed (apt-get install gnuplot-nox); no plots drawn";
    return {};
  }
  const auto plot_dir = dir / "plots", data_dir = plot_dir / "data";
  std::filesystem::create_directories(data_dir);
  std::vector<std::string> pngs;
  // Paths relative to plots/: the script changes to its own directory, so `gnuplot
  // path/to/plots.gp` redraws from anywhere, and the report can move.
  std::string script = fmt::format(
      "# Redraws every plot of this report: gnuplot path/to/plots/plots.gp (from any directory).\n"
      "# Edit and rerun; cdf_log = 1 draws the error CDFs on a log axis.\n"
      "here = ARG0; i = strlen(here)\n"
      "while (i > 0 && here[i:i] ne \"/\") {{ i = i - 1 }}\n"
      "if (i > 1) {{ cd here[1:i-1] }}\n"
      "cdf_log = {}\n"
      "# csipos draws into name.png.partial (suffix set with -e) and renames each when all are drawn.\n"
      "if (!exists(\"suffix\")) suffix = \"\"\n"
      "set grid ytics\n",
      options.cdf_log_x ? 1 : 0);
  const auto output = [&](const std::string& name, int width, int height) {
    script += fmt::format("set terminal pngcairo size {},{} font 'Sans,11'\nset output {}.suffix\n", width, height,
                          quoted(name));
    pngs.push_back("plots/" + name);
  };
  const auto data_file = [&](const std::string& name, const std::string& rows) {
    io::write_text_file(data_dir / name, rows);
    return quoted("data/" + name);
  };
  const std::size_t d = static_cast<std::size_t>(r.num_dims);
  for (const auto in_suite : r.suites) {
    const auto ms = methods_of(r, in_suite);
    if (ms.empty()) continue;
    const auto s = slug(to_string(in_suite));
    // Bars: mean / median / p95 per method (the paper's Figs. 9-11), one cluster per method,
    // drawn across so the methods' names read horizontally, the first method on top.
    std::string bars;
    for (const auto* m : ms) {
      bars += fmt::format("{}\t{:.4f}\t{:.4f}\t{:.4f}\n", quoted(m->name), 100 * m->summary.mean_m,
                          100 * m->summary.median_m, 100 * m->summary.p95_m);
    }
    const auto bars_file = data_file("bars-" + s + ".dat", bars);
    output("bars-" + s + ".png", 1300, 150 + 34 * static_cast<int>(ms.size()));
    script += fmt::format(
        "set title {0}\nset xlabel 'distance error [cm]'\nset xrange [0:*]\nset yrange [-{1}.6:0.6]\nset grid xtics\n"
        "set ytics scale 0 noenhanced\nset key outside right top\nset style fill solid 0.85 border -1\n"
        "plot {2} using (0):(-$0+0.28):(0):2:(-$0+0.16):(-$0+0.40) with boxxyerror lc rgb '#1f77b4' title 'mean', "
        "'' using (0):(-$0):(0):3:(-$0-0.12):(-$0+0.12):ytic(1) with boxxyerror lc rgb '#2ca02c' title 'median', "
        "'' using (0):(-$0-0.28):(0):4:(-$0-0.40):(-$0-0.16) with boxxyerror lc rgb '#ff7f0e' title '95th percentile'\n"
        "unset style\nset ytics scale default autofreq\nset xrange [*:*]\nset yrange [*:*]\nunset grid\nset grid ytics\n"
        "unset xlabel\nset key default\n",
        quoted(to_string(in_suite) + ": distance errors on the test set"), ms.size() - 1, bars_file);
    // CDFs on a linear axis up to 1.15 x the largest 95th percentile, where the worst method
    // reaches 0.95 (the longest tails would squeeze the curves into the left edge); cdf_log = 1
    // shows the whole range on a log axis. The paper's rows in one plot, as its figures show
    // them; the rows beyond the paper in another (its best few, by mean, and the paper's best
    // row dashed for reference), so that neither is a tangle of twenty curves.
    const auto draw_cdf = [&](const std::string& name, const std::string& title, const std::vector<const method_result*>& rows_of,
                              const method_result* reference) {
      std::vector<const method_result*> curves = rows_of;
      if (reference) curves.push_back(reference);
      std::string cdf_plot;
      double x95 = 0.0, x_min = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < curves.size(); ++i) {
        auto e = curves[i]->errors;
        std::sort(e.begin(), e.end());
        std::string rows;
        for (std::size_t k = 0; k < e.size(); ++k) {
          rows += fmt::format("{:.5f}\t{:.5f}\n", 100 * e[k], static_cast<double>(k + 1) / static_cast<double>(e.size()));
          if (e[k] > 0) x_min = std::min(x_min, 100 * e[k]);
        }
        x95 = std::max(x95, 100 * curves[i]->summary.p95_m);
        const bool is_reference = reference && i + 1 == curves.size();
        // gnuplot cycles 8 colours: later methods get dashes so no two lines look alike.
        cdf_plot += fmt::format("{}{} using 1:2 with lines lw {} dt {} {}title {}", i ? ", " : "",
                                data_file(fmt::format("{}-{}.dat", name, i), rows), is_reference ? 3 : 2,
                                is_reference ? 2 : 1 + static_cast<int>(i / 8), is_reference ? "lc rgb '#444444' " : "",
                                quoted(curves[i]->name + (is_reference ? " (the paper's best here)" : "")));
      }
      output(name + ".png", 1300, 560 + 22 * static_cast<int>((curves.size() + 1) / 2));
      script += fmt::format(
          "set title {}\nset xlabel 'distance error [cm]'\nset ylabel 'share of test samples'\n"
          "set key below maxrows {} noenhanced\nset yrange [0:1]\nset ytics 0.1\n"
          "if (cdf_log) {{ set logscale x; set xrange [{:.4g}:*] }} else {{ set xrange [0:{:.4g}] }}\n"
          "plot {}\nunset logscale x\nset xrange [*:*]\nunset yrange\nset ytics autofreq\nunset xlabel\nunset ylabel\nset key default\n",
          quoted(title), (curves.size() + 1) / 2, std::isfinite(x_min) ? x_min : 0.1, x95 > 0 ? 1.15 * x95 : 1.0, cdf_plot);
    };
    std::vector<const method_result*> paper_rows, beyond_rows;
    for (const auto* m : ms) (m->extra ? beyond_rows : paper_rows).push_back(m);
    if (paper_rows.empty() || beyond_rows.empty()) {
      draw_cdf("cdf-" + s, to_string(in_suite) + ": error CDF", ms, nullptr);
    } else {
      const auto by_mean = [](const method_result* a, const method_result* b) { return a->summary.mean_m < b->summary.mean_m; };
      std::sort(beyond_rows.begin(), beyond_rows.end(), by_mean);
      if (beyond_rows.size() > max_beyond_curves) beyond_rows.resize(max_beyond_curves);
      const auto* best_paper = *std::min_element(paper_rows.begin(), paper_rows.end(), by_mean);
      draw_cdf("cdf-" + s, to_string(in_suite) + ": error CDF of the paper's methods", paper_rows, nullptr);
      draw_cdf("cdf-beyond-" + s, fmt::format("{}: error CDF of the best rows beyond the paper (* in the table)", to_string(in_suite)),
               beyond_rows, best_paper);
    }
    // Reliability: the share of truths inside each nominal ellipse against the nominal share;
    // on the diagonal a covariance describes its errors, above it is too wide, below too narrow.
    {
      std::vector<const method_result*> curves;
      for (const auto* m : paper_rows) {
        if (m->coverage) curves.push_back(m);
      }
      for (const auto* m : beyond_rows) {
        if (m->coverage && curves.size() < 12) curves.push_back(m);
      }
      if (paper_rows.empty() || beyond_rows.empty()) {
        curves.clear();
        for (const auto* m : ms) {
          if (m->coverage) curves.push_back(m);
        }
      }
      if (!curves.empty()) {
        std::vector<double> radius2(100);  // chi-square quantiles of the nominal shares 0.01 ... 0.99
        for (int k = 1; k < 100; ++k) radius2[static_cast<std::size_t>(k)] = eval::chi_square_quantile(k / 100.0, r.num_dims);
        std::string plot = "x with lines lw 1 dt 2 lc rgb '#888888' title 'nominal'";
        for (std::size_t i = 0; i < curves.size(); ++i) {
          std::string rows = "0\t0\n";
          for (int k = 1; k < 100; ++k) {
            const double nominal = k / 100.0, r2 = radius2[static_cast<std::size_t>(k)];
            const auto inside = std::count_if(curves[i]->mahalanobis2.begin(), curves[i]->mahalanobis2.end(),
                                              [&](double m2) { return m2 <= r2; });
            rows += fmt::format("{:.2f}\t{:.5f}\n", nominal,
                                static_cast<double>(inside) / static_cast<double>(curves[i]->mahalanobis2.size()));
          }
          plot += fmt::format(", {} using 1:2 with lines lw 2 dt {} title {}", data_file(fmt::format("reliability-{}-{}.dat", s, i), rows),
                              1 + static_cast<int>(i / 8), quoted(curves[i]->name + (curves[i]->extra ? " *" : "")));
        }
        output("reliability-" + s + ".png", 1300, 720);
        script += fmt::format(
            "set title {}\nset xlabel 'nominal share inside the ellipse'\nset ylabel 'true positions inside'\n"
            "set key outside right top noenhanced\nset xrange [0:1]\nset yrange [0:1]\nset size ratio -1\nplot {}\n"
            "set size noratio\nset xrange [*:*]\nset yrange [*:*]\nunset xlabel\nunset ylabel\nset key default\n",
            quoted(to_string(in_suite) + ": covariance reliability (above the diagonal: too wide, below: too narrow)"), plot);
      }
    }
    // Ground truth vs. estimates (Fig. 12): the first single map, the stacked net, Gaussian conflation.
    if (d >= 2 && in_suite != suite::grid_sweep) {
      std::vector<const method_result*> picks;
      for (const auto* m : ms) {
        if (m->extra) continue;
        const auto& id = m->method;
        const bool single = id.what == method::kind::single_network, stacked = id.what == method::kind::stacked_network,
                   gauss = id.rule == fusion::method::gaussian_conflation;
        if ((single && picks.empty()) || stacked || gauss || in_suite == suite::compare) picks.push_back(m);
      }
      if (!picks.empty()) {
        std::string truth_rows;
        for (std::size_t i = 0; i < r.test_positions.size() / d; ++i) {
          truth_rows += fmt::format("{:.5f}\t{:.5f}\n", r.test_positions[i * d], r.test_positions[i * d + 1]);
        }
        const auto truth_file = data_file("truth.dat", truth_rows);
        output("scatter-" + s + ".png", 480 * static_cast<int>(picks.size()) + 80, 520);
        script += fmt::format(
            "set multiplot layout 1,{} title 'test positions (grey) and estimates (blue)'\nset size ratio -1\nunset key\n"
            "set xlabel 'x [m]'\nset ylabel 'y [m]'\n",
            picks.size());
        for (std::size_t i = 0; i < picks.size(); ++i) {
          std::string rows;
          for (std::size_t k = 0; k < picks[i]->errors.size(); ++k) {
            rows += fmt::format("{:.5f}\t{:.5f}\t{:.5f}\n", picks[i]->estimates[k * d], picks[i]->estimates[k * d + 1],
                                100 * picks[i]->errors[k]);
          }
          script += fmt::format(
              "set title {} noenhanced\nplot {} using 1:2 with points pt 7 ps 0.25 lc rgb '#999999', {} using 1:2 with points "
              "pt 7 ps 0.3 lc rgb '#1f77b4'\n",
              quoted(fmt::format("{} (mean {:.1f} cm)", picks[i]->name, 100 * picks[i]->summary.mean_m)), truth_file,
              data_file(fmt::format("scatter-{}-{}.dat", s, i), rows));
        }
        script += "unset multiplot\nset size noratio\nunset xlabel\nunset ylabel\nset key\n";
      }
    }
  }
  // Grid sweep: errors against K (Fig. 7).
  if (const auto ms = methods_of(r, suite::grid_sweep); !ms.empty()) {
    std::string rows;
    for (const auto* m : ms) {
      rows += fmt::format("{}\t{:.4f}\t{:.4f}\t{:.4f}\n", m->method.grid_count, 100 * m->summary.mean_m, 100 * m->summary.median_m,
                          100 * m->summary.p95_m);
    }
    const auto file = data_file("grid-sweep.dat", rows);
    output("grid-size.png", 1000, 600);
    script += fmt::format(
        "set title 'grid resolution (K x K grid)'\nset xlabel 'K'\nset ylabel 'distance error [cm]'\nset key top right\n"
        "set yrange [0:*]\n"
        "plot {0} using 1:2 with linespoints lw 2 title 'mean', {0} using 1:3 with linespoints lw 2 title 'median', "
        "{0} using 1:4 with linespoints lw 2 title '95th percentile'\nunset xlabel\nunset ylabel\nunset yrange\n",
        file);
  }
  // One test sample's maps per network next to the fused map: each grid point a square shaded
  // by its probability, the truth a red cross, each map's estimate (its mean, G p) a circle.
  for (const auto& e : r.examples) {
    if (d < 2) continue;
    const auto s = slug(to_string(e.suite));
    const int panels = static_cast<int>(e.maps.size());
    const int columns = std::min(panels, 4), rows_of_panels = (panels + columns - 1) / columns;
    output("maps-" + s + ".png", 500 * columns + 60, 460 * rows_of_panels + 60);
    script += fmt::format(
        "set multiplot layout {},{} title {}\nset size ratio -1\nunset key\n"
        "set palette defined (0 'white', 1 '#08306b')\nset cbrange [0:*]\n"
        "set xlabel 'x [m]'\nset ylabel 'y [m]'\n",
        rows_of_panels, columns,
        quoted(fmt::format("{}: probability maps of test sample {} - truth (red cross), each map's estimate (orange circle)", to_string(e.suite),
                           e.row)));
    const auto truth_file = data_file(fmt::format("maps-{}-truth.dat", s), fmt::format("{:.5f}\t{:.5f}\n", e.truth[0], e.truth[1]));
    // A regular grid is drawn as an image, one cell per point; an irregular one as squares about
    // the points' spacing on the page.
    int cells = 1;
    for (const int n : e.grid_shape) cells *= n;
    const bool regular = e.grid_shape.size() == 2 && static_cast<std::size_t>(cells) * d == e.grid_points.size();
    const double point_size = std::clamp(300.0 / (8.0 * std::sqrt(static_cast<double>(e.grid_points.size() / d))), 0.3, 4.0);
    for (std::size_t b = 0; b < e.maps.size(); ++b) {
      std::string rows;
      double mean[2] = {0, 0}, mass = 0;
      for (std::size_t k = 0; k < e.maps[b].size(); ++k) {
        rows += fmt::format("{:.5f}\t{:.5f}\t{:.6g}\n", e.grid_points[k * d], e.grid_points[k * d + 1], e.maps[b][k]);
        mean[0] += e.maps[b][k] * e.grid_points[k * d];
        mean[1] += e.maps[b][k] * e.grid_points[k * d + 1];
        mass += e.maps[b][k];
      }
      if (mass > 0) mean[0] /= mass, mean[1] /= mass;
      const double error_cm = 100 * std::hypot(mean[0] - e.truth[0], mean[1] - e.truth[1]);
      script += fmt::format(
          "set title {} noenhanced\nplot {} using 1:2:3 {}, {} using 1:2 with points pt 6 ps 2.5 lw 3 lc rgb '#ff7f0e', "
          "{} using 1:2 with points pt 2 ps 2.5 lw 3 lc rgb 'red'\n",
          quoted(fmt::format("{} (error {:.1f} cm)", e.names[b], error_cm)), data_file(fmt::format("maps-{}-{}.dat", s, b), rows),
          regular ? std::string("with image") : fmt::format("with points pt 5 ps {:.2f} lc palette", point_size),
          data_file(fmt::format("maps-{}-{}-estimate.dat", s, b), fmt::format("{:.5f}\t{:.5f}\n", mean[0], mean[1])),
          truth_file);
    }
    script += "unset multiplot\nset size noratio\nunset xlabel\nunset ylabel\nset key\n";
  }
  script += "unset output\n";
  const auto script_file = plot_dir / "plots.gp";
  io::write_text_file(script_file, script);
  const auto log = plot_dir / "gnuplot.log";
  const auto cmd =
      fmt::format("gnuplot -e \"suffix='.partial'\" {} 2> {}", shell_quoted(script_file.string()), shell_quoted(log.string()));
  if (std::system(cmd.c_str()) != 0) {
    for (const auto& p : pngs) {  // no half-drawn plot stays behind
      auto partial = dir / p;
      partial += ".partial";
      std::error_code ec;
      std::filesystem::remove(partial, ec);
    }
    raise("gnuplot failed on '{}'; see '{}'", script_file.string(), log.string());
  }
  std::error_code ec;
  if (std::filesystem::exists(log, ec) && std::filesystem::file_size(log, ec) == 0) std::filesystem::remove(log, ec);
  for (const auto& p : pngs) {
    const auto png = dir / p;
    auto partial = png;
    partial += ".partial";
    rename_into_place(partial, png);
  }
  return pngs;
}

}  // namespace csipos::experiment
