#include "ratchet/sim/geometry/pair_set.h"

#include <cmath>

#include "ratchet/sim/core/random.h"
#include "ratchet/sim/geometry/overlap.h"

namespace ratchet {

namespace {

// Neighbours in the tessellation: cells that share an edge of positive length. Found from the
// polygons themselves (centroid distance, then a touching test), so no CGAL is needed here.
std::vector<std::pair<int, int>> neighbour_pairs(const VoronoiSample& s) {
  std::vector<std::pair<int, int>> out;
  const int n = static_cast<int>(s.grains.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double reach = s.grains[i].bounding_radius() + s.grains[j].bounding_radius();
      if ((s.centroids[i] - s.centroids[j]).squaredNorm() > reach * reach) continue;
      // Shared edge: push j towards i by a hair and look for a real chord.
      const Vec2 d = (s.centroids[j] - s.centroids[i]).normalized();
      const Overlap o =
          overlap(s.grains[i], Pose{s.centroids[i], {}}, s.grains[j], Pose{s.centroids[j] - 1e-6 * d, {}});
      if (o.kind == OverlapKind::kContact && o.chord_length() > 1e-3 * s.def.cell) out.emplace_back(i, j);
    }
  return out;
}

double depth_of(const Overlap& o) {
  const double chord = o.chord_length();
  return (o.kind == OverlapKind::kContact && chord > 0.0) ? o.area / chord : 0.0;
}

}  // namespace

std::vector<GrainPair> make_pair_set(const VoronoiSample& sample, const PairSetDef& def) {
  std::vector<GrainPair> out;
  const auto pairs = neighbour_pairs(sample);
  if (pairs.empty()) return out;
  Rng rng(def.seed);
  for (int m = 0; static_cast<int>(out.size()) < def.count && m < 20 * def.count; ++m) {
    const auto [i, j] = pairs[m % pairs.size()];
    const ConvexPolygon& a = sample.grains[i];
    const ConvexPolygon& b = sample.grains[j];
    const double size = std::sqrt(0.5 * (a.area() + b.area()));
    const double target = size * rng.uniform(def.min_depth, def.max_depth);
    const double ta = rng.uniform(-def.max_turn, def.max_turn);
    const double tb = rng.uniform(-def.max_turn, def.max_turn);
    const Vec2 ca = sample.centroids[i] + def.offset;
    const Vec2 dir = (sample.centroids[j] - sample.centroids[i]).normalized();
    const Vec2 cb0 = sample.centroids[j] + def.offset;
    // Bisection on the shift of b along the centroid line: depth grows as b moves towards a.
    double lo = -0.1 * size, hi = 0.5 * size;  // shift (positive = apart)
    const Pose pa = Pose::from(ca, ta);
    auto depth_at = [&](double shift) {
      return depth_of(overlap(a, pa, b, Pose::from(cb0 + shift * dir, tb)));
    };
    if (depth_at(lo) < target || depth_at(hi) > 0.0) continue;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (depth_at(mid) > target ? lo : hi) = mid;
    }
    GrainPair g{i, j, pa, Pose::from(cb0 + lo * dir, tb), depth_at(lo)};
    if (g.depth <= 0.0) continue;
    out.push_back(g);
  }
  return out;
}

}  // namespace ratchet
