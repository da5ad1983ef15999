// SPDX-License-Identifier: MIT
#include "commands.h"
#include "sibling_commands.h"
#include "csipos/core/best_effort_output.h"
#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/heap_policy.h"
#include "csipos/core/partial_files.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <exception>
#include <new>
#include <regex>
#include <string>
#include <string_view>
#include <vector>
#include <thread>

namespace csipos::app {

int default_thread_count() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

int thread_count(int requested) {
  if (requested == 0) return default_thread_count();
  const int most = 4 * default_thread_count();
  if (requested < 1 || requested > most) {
    usage("--threads {}: must be in [1, {}] (up to 4 x the {} cores)", requested, most, default_thread_count());
  }
  return requested;
}

namespace {

// CLI11's wording where it reads as its own internals: "--ap: At Most 1 required but received 2".
std::string in_user_terms(const std::string& text) {
  static const std::regex once(R"(^(\S+): At Most 1 required but received (\d+)$)");
  return std::regex_replace(text, once, "$1 is given $2 times; give it once");
}

// "csipos train" for a parsed subcommand, "csipos" before one.
std::string command_name(const CLI::App& app) {
  std::string name = "csipos";
  for (const auto* sub : app.get_subcommands()) name += " " + sub->get_name();
  return name;
}

}  // namespace

CLI::App* add_sibling_subcommand(CLI::App& app, std::string_view command) {
  const auto* c = std::ranges::find(sibling_commands, command, &sibling_command::command);
  CSIPOS_CHECK(c != sibling_commands.end(), "'{}' is not in sibling_commands", command);
  return app.add_subcommand(std::string(c->command), std::string(c->description));
}

void set_up_app(CLI::App& app) {
  app.name("csipos");
  app.description("csipos: CSI-based indoor positioning with probability fusion");
  app.require_subcommand(1);
  app.set_version_flag("--version", "csipos 0.1.0");
}

namespace {

// Every command's name: this executable's and its siblings' (the launcher sends an unknown one
// to the batch executable, whose CLI11 would only say "A subcommand is required").
std::vector<std::string> command_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  for (const auto& c : sibling_commands) {
    if (std::ranges::find(names, c.command) == names.end()) names.emplace_back(c.command);
  }
  std::ranges::sort(names);
  return names;
}

}  // namespace

int run_cli(CLI::App& app, int argc, char** argv) {
  // Large training batches and capture rows allocate and free hundreds of MB; keep freed memory
  // for reuse (core/heap_policy.h: ~1.5x training throughput, measured).
  use_reusable_heap();
  // An interrupted command leaves no <name>.partial behind (core/partial_files.h).
  install_partial_cleanup();
  // One style: "csipos <command>: <what>: <why>"; exit 2 for usage errors (CLI11's own codes,
  // 101-115, are mapped), 1 for everything that went wrong while running, 70 for a bug.
  if (argc < 2 || argv[1][0] != '-') {
    const auto names = command_names(app);
    if (argc < 2 || std::ranges::find(names, std::string_view(argv[1])) == names.end()) {
      print_best_effort(stderr, "csipos: {}; the commands: {}\nRun 'csipos --help' for what each does.\n",
                        argc < 2 ? std::string("give a command") : fmt::format("unknown command '{}'", argv[1]), fmt::join(names, ", "));
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    const auto name = command_name(app);
    print_best_effort(stderr, "{}: {}\nRun '{} --help' for the options.\n", name, in_user_terms(e.what()), name);
    return 2;
  } catch (const usage_error& e) {
    const auto name = command_name(app);
    print_best_effort(stderr, "{}: {}\nRun '{} --help' for the options.\n", name, e.what(), name);
    return 2;
  } catch (const error& e) {
    print_best_effort(stderr, "{}: {}\n", command_name(app), e.what());
    return 1;
  } catch (const internal_error& e) {
    print_best_effort(stderr, "{}: {} (please report this)\n", command_name(app), e.what());
    return 70;
  } catch (const std::bad_alloc&) {
    print_best_effort(stderr, "{}: out of memory (a size too large for this machine?)\n", command_name(app));
    return 1;
  } catch (const std::exception& e) {
    print_best_effort(stderr, "{}: {}\n", command_name(app), e.what());
    return 1;
  }
  return 0;
}

}  // namespace csipos::app
