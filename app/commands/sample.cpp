// `ratchet sample`: the paper's Voronoi sample, its statistics beside the paper's, and its polygons.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include "commands/commands.h"
#include "io/atomic_file.h"
#include "ratchet/sim/geometry/voronoi.h"

namespace ratchet::app {

namespace {

struct SampleOptions {
  int nx = 20, ny = 20;
  double cell = 1.0;
  std::uint64_t seed = 1;
  int seeds = 1;
  std::string out = "out/sample";
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// s padded with spaces to `width` characters (UTF-8 code points, not bytes: "±" is two bytes).
std::string pad(const std::string& s, int width) {
  int n = 0;
  for (const char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return s + std::string(static_cast<std::size_t>(std::max(0, width - n)), ' ');
}

int run_sample(const SampleOptions& o) {
  namespace fs = std::filesystem;
  if (static_cast<std::uint64_t>(o.seeds - 1) > std::numeric_limits<std::uint64_t>::max() - o.seed)
    throw UsageError("--seed " + std::to_string(o.seed) + " with --seeds " + std::to_string(o.seeds) +
                     ": the last seed would pass 2^64 - 1");
  const fs::path dir(o.out);
  io::ensure_directory(dir);

  std::ostringstream csv;
  csv << "# Voronoi sample polygons: one row per vertex, counter-clockwise, in the sample frame.\n"
      << "# units: x, y in l; the lattice side is " << o.cell << " l, so the sample is [0, " << o.nx * o.cell
      << "] x [0, " << o.ny * o.cell << "]\n"
      << "seed,grain,vertex,x,y\n";
  csv.precision(17);
  VoronoiStats sum{};
  double var_area = 0.0, var_std = 0.0;
  std::ostringstream json_samples;
  json_samples.precision(10);
  for (int k = 0; k < o.seeds; ++k) {
    const VoronoiDef def{o.nx, o.ny, o.cell, o.seed + static_cast<std::uint64_t>(k)};
    auto made = make_voronoi_sample(def);
    if (!made) throw UsageError("sample: " + made.error());
    const VoronoiSample& s = made.value();
    for (std::size_t g = 0; g < s.grains.size(); ++g)
      for (int v = 0; v < s.grains[g].size(); ++v) {
        const Vec2 p = s.centroids[g] + s.grains[g].vertex(v);
        csv << def.seed << ',' << g << ',' << v << ',' << p.x() << ',' << p.y() << '\n';
      }
    const VoronoiStats st = voronoi_stats(s);
    sum.count += st.count;
    sum.mean_area += st.mean_area / o.seeds;
    sum.area_std += st.area_std / o.seeds;
    var_std += st.area_std * st.area_std / o.seeds;
    var_area += st.mean_area * st.mean_area / o.seeds;
    sum.fraction_4_to_8 += st.fraction_4_to_8 / o.seeds;
    sum.mean_edges += st.mean_edges / o.seeds;
    sum.mean_edges_bulk += st.mean_edges_bulk / o.seeds;
    sum.min_edges = k == 0 ? st.min_edges : std::min(sum.min_edges, st.min_edges);
    sum.max_edges = std::max(sum.max_edges, st.max_edges);
    for (std::size_t e = 0; e < st.edge_histogram.size(); ++e) sum.edge_histogram[e] += st.edge_histogram[e];
    json_samples << (k ? ",\n    " : "") << "{\"seed\": " << def.seed << ", \"area_std\": " << st.area_std
                 << ", \"fraction_4_to_8\": " << st.fraction_4_to_8 << ", \"mean_edges\": " << st.mean_edges
                 << "}";
  }
  const double spread_std = std::sqrt(std::max(0.0, var_std - sum.area_std * sum.area_std));

  std::printf("Voronoi sample %d x %d, cell %g, seed %llu", o.nx, o.ny, o.cell,
              static_cast<unsigned long long>(o.seed));
  if (o.seeds > 1)
    std::printf("..%llu (%d samples, averaged)", static_cast<unsigned long long>(o.seed + o.seeds - 1),
                o.seeds);
  std::printf("\n\n  %-28s %-14s %s\n", "", "Ratchet", "paper / MODEL.md");
  std::printf("  %-28s %-14d %s\n", "grains per sample", sum.count / o.seeds, "400 (paper)");
  std::printf("  %-28s %-14s %s\n", "mean area (l^2)", fmt("%.4f", sum.mean_area).c_str(), "1 (paper)");
  std::printf("  %-28s %s %s\n", "area std dev (l^2)",
              pad(fmt("%.4f", sum.area_std) + (o.seeds > 1 ? fmt(" ±%.3f", spread_std) : ""), 14).c_str(),
              "0.245 ± 0.015 (MODEL.md; the paper's \"variance 0.36 l^2\" has wrong units)");
  std::printf("  %-28s %-14s %s\n", "cells with 4-8 edges",
              fmt("%.2f %%", 100.0 * sum.fraction_4_to_8).c_str(), "98.7 % (paper)");
  std::printf("  %-28s %-14s %s\n", "mean edges, all cells", fmt("%.3f", sum.mean_edges).c_str(),
              "~5.8 with clipped border cells (MODEL.md)");
  std::printf("  %-28s %-14s %s\n", "mean edges, bulk cells",
              std::isfinite(sum.mean_edges_bulk) ? fmt("%.3f", sum.mean_edges_bulk).c_str() : "n/a (none)",
              "6 (paper)");
  std::printf("  %-28s %d-%d\n", "edges, min-max", sum.min_edges, sum.max_edges);
  std::printf("  %-28s", "edge-count histogram");
  for (int e = 0; e < static_cast<int>(sum.edge_histogram.size()); ++e)
    if (sum.edge_histogram[e]) std::printf(" %d:%d", e, sum.edge_histogram[e]);
  std::printf("\n\n");

  const fs::path poly_path = dir / "polygons.csv", json_path = dir / "sample.json";
  io::write_atomic(poly_path, csv.str());
  std::ostringstream js;
  js.precision(10);
  js << "{\n  \"generator\": \"ratchet " << RATCHET_VERSION << "\",\n  \"nx\": " << o.nx
     << ",\n  \"ny\": " << o.ny << ",\n  \"cell\": " << o.cell << ",\n  \"first_seed\": " << o.seed
     << ",\n  \"samples\": " << o.seeds << ",\n  \"mean_area\": " << sum.mean_area
     << ",\n  \"area_std\": " << sum.area_std << ",\n  \"fraction_4_to_8\": " << sum.fraction_4_to_8
     << ",\n  \"mean_edges\": " << sum.mean_edges << ",\n  \"mean_edges_bulk\": "
     << (std::isfinite(sum.mean_edges_bulk) ? fmt("%.10g", sum.mean_edges_bulk) : std::string("null"))
     << ",\n  \"per_sample\": [\n    " << json_samples.str()
     << "\n  ],\n  \"polygons\": \"polygons.csv\"\n}\n";
  io::write_atomic(json_path, js.str());
  std::printf("wrote %s and %s\n", poly_path.c_str(), json_path.c_str());
  return 0;
}

}  // namespace

void add_sample_command(CLI::App& app, Runner& run) {
  auto opts = std::make_shared<SampleOptions>();
  CLI::App* sub =
      app.add_subcommand("sample", "Generate the paper's Voronoi sample and compare its statistics");
  sub->add_option("--nx", opts->nx, "lattice columns")->check(CLI::Range(1, 2000))->capture_default_str();
  sub->add_option("--ny", opts->ny, "lattice rows")->check(CLI::Range(1, 2000))->capture_default_str();
  sub->add_option("--cell", opts->cell, "lattice side (unit: l), 1e-6 ... 1e6")
      ->check(positive_number())
      ->check(CLI::Range(1e-6, 1e6))  // beyond, the cells' vertices are lost to rounding or overflow
      ->capture_default_str();
  sub->add_option("--seed", opts->seed, "random seed of the first sample")
      ->check(CLI::Validator(
          [](std::string& s) {  // CLI11 would read -1 as 2^64 - 1, and 2^64 and beyond as 2^64 - 1
            std::uint64_t v = 0;
            const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
            return ec == std::errc() && end == s.data() + s.size() && !s.empty()
                       ? std::string()
                       : "must be a whole number from 0 to 2^64 - 1 (18446744073709551615), got " + s;
          },
          "0 .. 2^64-1"))
      ->capture_default_str();
  sub->add_option("--seeds", opts->seeds, "number of samples (seeds seed, seed+1, ...) to average over")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  sub->add_option("-o,--out", opts->out, "output directory (polygons.csv, sample.json)")
      ->check(out_directory())
      ->capture_default_str();
  sub->footer(
      "Example: ratchet sample --seeds 6 -o out/sample\n"
      "polygons.csv columns: seed, grain, vertex, x, y (unit: l), vertices counter-clockwise.");
  sub->callback([opts, &run] { run = [opts] { return run_sample(*opts); }; });
}

}  // namespace ratchet::app
