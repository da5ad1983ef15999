// SPDX-License-Identifier: MIT
#include "csipos/experiment/report.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <cstdio>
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

}  // namespace

std::string results_json(const experiment_report& r) {
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario;
  j["n_train"] = r.num_train;
  j["n_test"] = r.num_test;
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
                       {"extra", m.extra}});
  }
  j["methods"] = methods;
  auto suites = nlohmann::ordered_json::array();
  for (const auto s : r.suites) suites.push_back(to_string(s));
  j["suites"] = suites;
  j["train_file"] = r.train_file;
  j["test_file"] = r.test_file;
  j["elapsed_s"] = r.elapsed_s;
  return j.dump(2) + "\n";
}

std::string results_markdown(const experiment_report& r, const std::vector<std::string>& plots) {
  std::string md = fmt::format("# csipos experiment: {}\n\n{} training rows (`{}`), {} test rows (`{}`), "
                               "{} grid; {:.0f} s in total.\n",
                               r.scenario, r.num_train, r.train_file, r.num_test, r.test_file,
                               fmt::join(r.grid, " x "), r.elapsed_s);
  for (const auto in_suite : r.suites) {
    md += fmt::format("\n## {}\n\n| method | features | mean [cm] | median [cm] | p95 [cm] | reals sent | train [s] | "
                      "infer [us/sample] |\n|---|---|---:|---:|---:|---:|---:|---:|\n",
                      to_string(in_suite));
    for (const auto* m : methods_of(r, in_suite)) {
      md += fmt::format("| {}{} | {} | {:.2f} | {:.2f} | {:.2f} | {} | {:.1f} | {:.0f} |\n", m->name, m->extra ? " *" : "",
                        m->features, 100 * m->summary.mean_m, 100 * m->summary.median_m, 100 * m->summary.p95_m,
                        m->transfer_reals, m->train_s, m->infer_us_per_sample);
    }
    bool any_extra = false;
    for (const auto* m : methods_of(r, in_suite)) any_extra = any_extra || m->extra;
    if (any_extra) {
      md += "\n\\* beyond the paper: the offset-invariant features (autocorr-freq), or a fusion rule the paper does not "
            "have (tempered or refined conflation, full-covariance Gaussian conflation).\n";
    }
    // This suite's plots only: "multi-antenna" is also the tail of "multi-point-multi-antenna".
    const auto own = slug(to_string(in_suite)) + ".png";
    for (const auto& p : plots) {
      for (const char* kind : {"plots/bars-", "plots/cdf-", "plots/scatter-", "plots/maps-"}) {
        if (p == kind + own) md += fmt::format("\n![{}]({})\n", p, p);
      }
      if (in_suite == suite::grid_sweep && p == "plots/grid-size.png") md += fmt::format("\n![{}]({})\n", p, p);
    }
  }
  return md;
}

std::vector<std::string> write_plots(const experiment_report& r, const std::filesystem::path& dir, std::string& why_not) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    why_not = "gnuplot is not installed (apt-get install gnuplot-nox); no plots drawn";
    return {};
  }
  const auto plot_dir = dir / "plots", data_dir = plot_dir / "data";
  std::filesystem::create_directories(data_dir);
  std::vector<std::string> pngs;
  std::string script = "set terminal pngcairo size 1400,520 font 'Sans,10'\nset grid ytics\n";
  const auto output = [&](const std::string& name) {
    const auto png = plot_dir / name;
    script += fmt::format("set output {}\n", quoted(png.string() + ".partial"));
    pngs.push_back("plots/" + name);
  };
  const std::size_t d = static_cast<std::size_t>(r.num_dims);
  for (const auto in_suite : r.suites) {
    const auto ms = methods_of(r, in_suite);
    if (ms.empty()) continue;
    const auto s = slug(to_string(in_suite));
    // Bars: mean / median / p95 per method (the paper's Figs. 9-11), one cluster per method.
    std::string bars;
    for (const auto* m : ms) {
      bars += fmt::format("{}\t{:.4f}\t{:.4f}\t{:.4f}\n", quoted(m->name), 100 * m->summary.mean_m,
                          100 * m->summary.median_m, 100 * m->summary.p95_m);
    }
    io::write_text_file(data_dir / ("bars-" + s + ".dat"), bars);
    output("bars-" + s + ".png");
    script += fmt::format(
        "set title {}\nset style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.8 border -1\n"
        "set ylabel 'distance error [cm]'\nset xtics rotate by -30 left noenhanced\nset key top left\nset yrange [0:*]\n"
        "plot {} using 2:xtic(1) title 'mean', '' using 3 title 'median', '' using 4 title '95th percentile'\n"
        "unset style\nset xtics norotate\nunset yrange\n",
        quoted(to_string(in_suite) + ": distance errors on the test set"), quoted((data_dir / ("bars-" + s + ".dat")).string()));
    // CDFs.
    std::string cdf_plot;
    for (std::size_t i = 0; i < ms.size(); ++i) {
      auto e = ms[i]->errors;
      std::sort(e.begin(), e.end());
      std::string rows;
      for (std::size_t k = 0; k < e.size(); ++k) {
        rows += fmt::format("{:.5f}\t{:.5f}\n", 100 * e[k], static_cast<double>(k + 1) / static_cast<double>(e.size()));
      }
      const auto file = data_dir / fmt::format("cdf-{}-{}.dat", s, i);
      io::write_text_file(file, rows);
      // gnuplot cycles 8 colours: later methods get dashes so no two lines look alike.
      cdf_plot += fmt::format("{}{} using 1:2 with lines lw 2 dt {} title {}", i ? ", " : "", quoted(file.string()), 1 + i / 8,
                              quoted(ms[i]->name));
    }
    output("cdf-" + s + ".png");
    script += fmt::format(
        "set title {}\nset xlabel 'distance error [cm]'\nset ylabel 'share of test samples'\nset key bottom right noenhanced\n"
        "set logscale x\nset yrange [0:1]\nplot {}\nunset logscale x\nunset yrange\nunset xlabel\n",
        quoted(to_string(in_suite) + ": error CDF"), cdf_plot);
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
        const auto truth_file = data_dir / "truth.dat";
        io::write_text_file(truth_file, truth_rows);
        output("scatter-" + s + ".png");
        script += fmt::format("set multiplot layout 1,{}\nset size ratio -1\nunset key\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n",
                              picks.size());
        for (std::size_t i = 0; i < picks.size(); ++i) {
          std::string rows;
          for (std::size_t k = 0; k < picks[i]->errors.size(); ++k) {
            rows += fmt::format("{:.5f}\t{:.5f}\t{:.5f}\n", picks[i]->estimates[k * d], picks[i]->estimates[k * d + 1],
                                100 * picks[i]->errors[k]);
          }
          const auto file = data_dir / fmt::format("scatter-{}-{}.dat", s, i);
          io::write_text_file(file, rows);
          script += fmt::format(
              "set title {} noenhanced\nplot {} using 1:2 with points pt 7 ps 0.25 lc rgb '#999999', {} using 1:2 with points "
              "pt 7 ps 0.3 lc rgb '#1f77b4'\n",
              quoted(fmt::format("{} (mean {:.1f} cm)", picks[i]->name, 100 * picks[i]->summary.mean_m)),
              quoted(truth_file.string()), quoted(file.string()));
        }
        script += "unset multiplot\nset size noratio\nunset xlabel\nset key\n";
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
    const auto file = data_dir / "grid-sweep.dat";
    io::write_text_file(file, rows);
    output("grid-size.png");
    script += fmt::format(
        "set title 'grid resolution (K x K grid)'\nset xlabel 'K'\nset ylabel 'distance error [cm]'\nset key top right\n"
        "plot {0} using 1:2 with linespoints lw 2 title 'mean', {0} using 1:3 with linespoints lw 2 title 'median', "
        "{0} using 1:4 with linespoints lw 2 title '95th percentile'\nunset xlabel\n",
        quoted(file.string()));
  }
  // One sample's maps per network next to the fused map.
  for (const auto& e : r.examples) {
    if (d < 2) continue;
    const auto s = slug(to_string(e.suite));
    output("maps-" + s + ".png");
    script += fmt::format("set multiplot layout 1,{} title {}\nset size ratio -1\nunset key\nset palette defined (0 'white', 1 '#08306b')\n"
                          "set cbrange [0:*]\n",
                          e.maps.size(), quoted(fmt::format("{}: test sample {} (truth: red cross)", to_string(e.suite), e.row)));
    const auto truth_file = data_dir / fmt::format("maps-{}-truth.dat", s);
    io::write_text_file(truth_file, fmt::format("{:.5f}\t{:.5f}\n", e.truth[0], e.truth[1]));
    for (std::size_t b = 0; b < e.maps.size(); ++b) {
      std::string rows;
      for (std::size_t k = 0; k < e.maps[b].size(); ++k) {
        rows += fmt::format("{:.5f}\t{:.5f}\t{:.6g}\n", e.grid_points[k * d], e.grid_points[k * d + 1], e.maps[b][k]);
      }
      const auto file = data_dir / fmt::format("maps-{}-{}.dat", s, b);
      io::write_text_file(file, rows);
      script += fmt::format(
          "set title {} noenhanced\nplot {} using 1:2:3 with points pt 5 ps 1.2 lc palette, {} using 1:2 with points pt 2 ps 2 "
          "lw 2 lc rgb 'red'\n",
          quoted(e.names[b]), quoted(file.string()), quoted(truth_file.string()));
    }
    script += "unset multiplot\nset size noratio\nset key\n";
  }
  script += "unset output\n";
  const auto script_file = plot_dir / "plots.gp";
  io::write_text_file(script_file, script);
  const auto cmd = fmt::format("gnuplot {} 2> {}", quoted(script_file.string()), quoted((plot_dir / "gnuplot.log").string()));
  if (std::system(cmd.c_str()) != 0) {
    raise("gnuplot failed on '{}'; see '{}'", script_file.string(), (plot_dir / "gnuplot.log").string());
  }
  if (std::filesystem::exists(plot_dir / "gnuplot.log") && std::filesystem::file_size(plot_dir / "gnuplot.log") == 0) {
    std::filesystem::remove(plot_dir / "gnuplot.log");
  }
  for (const auto& p : pngs) {
    const auto png = dir / p;
    auto partial = png;
    partial += ".partial";
    if (std::filesystem::exists(partial)) std::filesystem::rename(partial, png);
  }
  return pngs;
}

}  // namespace csipos::experiment
