// Each subcommand registers its options on the CLI11 app and returns the function that runs it.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace ratchet::app {

using Runner = std::function<int()>;

/// Bad usage or bad input found after parsing: printed as one line, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One line on stderr when `threads` (of the option `option`) is more than the CPUs this process
/// may run on (World::usable_cpus): the results stay the same, the run gets slower.
void warn_if_oversubscribed(int threads, const char* option = "--threads");

void add_sample_command(CLI::App& app, Runner& run);
void add_bench_contacts_command(CLI::App& bench, Runner& run);
void add_run_command(CLI::App& app, Runner& run);
void add_bench_step_command(CLI::App& bench, Runner& run);
void add_sweep_command(CLI::App& app, Runner& run);
void add_figures_command(CLI::App& app, Runner& run);
void add_render_command(CLI::App& app, Runner& run);
void add_inspect_command(CLI::App& app, Runner& run);
void add_bench_render_command(CLI::App& bench, Runner& run);
void add_bench_accuracy_command(CLI::App& bench, Runner& run);
void add_serve_command(CLI::App& app, Runner& run);

}  // namespace ratchet::app
