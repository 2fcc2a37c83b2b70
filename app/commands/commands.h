// Each subcommand registers its options on the CLI11 app and returns the function that runs it.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

namespace ratchet::app {

/// A prepared sample above this volume fraction has packed back into its Voronoi tessellation
/// (the paper's samples: Φ0 = 0.845; a disordered packing here, 0.90–0.92): `sweep` and
/// `figures` say so.
constexpr double kTiled = 0.99;

using Runner = std::function<int()>;

/// Bad usage or bad input found after parsing: printed as one line, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A number option's check: finite and > 0 (positive_number) or ≥ 0 (non_negative_number).
/// CLI11's PositiveNumber and NonNegativeNumber said "Value -1 not in range 0.000000 to 1797…"
/// (the largest double written out in full, the smallest positive one as 0.000000).
inline CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(v))
          return "\"" + text + "\" is not a finite number";
        if (allow_zero ? v < 0.0 : v <= 0.0)
          return std::string(allow_zero ? "must be >= 0" : "must be > 0") + ", got " + text;
        return std::string();
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}
/// An output directory's path: not empty, and not a file that exists (which the command could only
/// fail to write into, with an I/O error instead of a usage one).
inline CLI::Validator out_directory() {
  return CLI::Validator(
      [](std::string& text) {
        if (text.empty()) return std::string("an empty path");
        std::error_code ec;
        if (std::filesystem::exists(text, ec) && !std::filesystem::is_directory(text, ec))
          return text + " is a file, not a directory";
        return std::string();
      },
      "DIR");
}

inline CLI::Validator positive_number() {
  return number_check(false);
}
inline CLI::Validator non_negative_number() {
  return number_check(true);
}

/// One line on stderr when `threads` (the option --threads) is more than the CPUs this process may
/// run on (World::usable_cpus): the results stay the same, the run gets slower.
void warn_if_oversubscribed(int threads);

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
