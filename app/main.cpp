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
