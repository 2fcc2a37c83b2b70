// ratchet: the command line. Exit codes: 0 success, 1 the run failed, 2 bad usage or bad input.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "commands/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"Ratchet: slow cyclic deformation of polygonal granular packings (2D DEM)", "ratchet"};
  app.set_version_flag("--version", std::string("ratchet ") + RATCHET_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Example: ratchet run assets/scenes/paper.toml -o out/paper --cycles 4 && ratchet figures out/paper\n"
      "Each subcommand has its own --help with an example.");

  ratchet::app::Runner run;
  ratchet::app::add_sample_command(app, run);
  ratchet::app::add_run_command(app, run);
  ratchet::app::add_sweep_command(app, run);
  ratchet::app::add_figures_command(app, run);
  ratchet::app::add_render_command(app, run);
  ratchet::app::add_serve_command(app, run);
  ratchet::app::add_inspect_command(app, run);
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks: print what a part of Ratchet costs");
  bench->require_subcommand(1);
  bench->footer("Example: ratchet bench contacts --pairs 2000 --reps 15");
  ratchet::app::add_bench_contacts_command(*bench, run);
  ratchet::app::add_bench_step_command(*bench, run);
  ratchet::app::add_bench_render_command(*bench, run);
  ratchet::app::add_bench_accuracy_command(*bench, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A first word that names no command: say so, rather than CLI11's "A subcommand is required".
    const CLI::App* named = nullptr;
    for (const CLI::App* sub : app.get_subcommands({}))
      if (argc > 1 && sub->check_name(argv[1])) named = sub;
    if (argc > 1 && argv[1][0] != '-' && named == nullptr) {
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({}))
        names += (names.empty() ? "" : ", ") + sub->get_name();
      std::fprintf(stderr, "ratchet: unknown command \"%s\" (commands: %s; see --help)\n", argv[1],
                   names.c_str());
      return 2;
    }
    if (argc > 2 && named && !named->get_subcommands({}).empty() && argv[2][0] != '-') {
      bool known = false;
      std::string names;
      for (const CLI::App* sub : named->get_subcommands({})) {
        known = known || sub->check_name(argv[2]);
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      if (!known) {
        std::fprintf(stderr, "ratchet %s: unknown command \"%s\" (commands: %s; see --help)\n", argv[1],
                     argv[2], names.c_str());
        return 2;
      }
    }
    std::fprintf(stderr, "ratchet: %s (see --help)\n", e.what());
    return 2;
  }
  try {
    return run ? run() : 2;
  } catch (const ratchet::app::UsageError& e) {
    std::fprintf(stderr, "ratchet: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ratchet: %s\n", e.what());
    return 1;
  }
}
