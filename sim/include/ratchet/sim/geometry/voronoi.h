// The paper's sample: one uniform random point per cell of a square lattice, each grain the
// Voronoi cell of its point clipped to the lattice rectangle (MODEL.md, Grains).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "ratchet/sim/geometry/polygon.h"

namespace ratchet {

/// What to generate. Validated by make_voronoi_sample.
struct VoronoiDef {
  int nx = 20;             ///< lattice columns
  int ny = 20;             ///< lattice rows
  double cell = 1.0;       ///< lattice side ℓ (unit: ℓ)
  std::uint64_t seed = 1;  ///< the same seed gives bitwise the same polygons
};

struct VoronoiSample {
  VoronoiDef def;
  double width = 0.0, height = 0.0;   ///< the lattice rectangle [0, width] × [0, height] (unit: ℓ)
  std::vector<Vec2> sites;            ///< the random point of each lattice cell, row by row
  std::vector<ConvexPolygon> grains;  ///< body-frame polygons, one per site
  std::vector<Vec2> centroids;        ///< each grain's centroid in the sample frame
  std::vector<bool> on_border;        ///< true where the cell was clipped by the rectangle
};

/// Generates the sample. Fails only on a bad definition (non-positive sizes, too many cells).
Result<VoronoiSample> make_voronoi_sample(const VoronoiDef& def);

/// The statistics MODEL.md checks against the paper.
struct VoronoiStats {
  int count = 0;
  double mean_area = 0.0;        ///< (unit: ℓ²)
  double area_std = 0.0;         ///< population standard deviation of the areas (unit: ℓ²)
  double fraction_4_to_8 = 0.0;  ///< share of cells with 4 to 8 edges
  double mean_edges = 0.0;       ///< over all cells
  double mean_edges_bulk =
      0.0;  ///< over the cells the rectangle did not clip; NaN when every cell is clipped
  int min_edges = 0, max_edges = 0;
  std::array<int, 17> edge_histogram{};  ///< [k] = cells with k edges (k ≥ 16 counted in [16])
};

VoronoiStats voronoi_stats(const VoronoiSample& sample);

}  // namespace ratchet
