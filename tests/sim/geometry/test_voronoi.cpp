// The Voronoi sample: a tessellation of the rectangle, the paper's statistics, and determinism.
#include <catch2/catch.hpp>
#include <cmath>

#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/geometry/voronoi.h"

using namespace ratchet;

TEST_CASE("voronoi: the cells tile the rectangle without overlap", "[geometry][voronoi]") {
  const auto s = make_voronoi_sample({20, 20, 1.0, 4}).value();
  REQUIRE(s.grains.size() == 400);
  double total = 0.0;
  for (const auto& g : s.grains) total += g.area();
  CHECK(std::abs(total - 400.0) <= 1e-10);  // rounding of 400 polygon areas of ~1 ℓ²
  // Every cell contains its own site, and neighbouring cells share edges but no area.
  for (std::size_t i = 0; i < s.grains.size(); ++i) {
    const Vec2 local = s.sites[i] - s.centroids[i];
    for (int k = 0; k < s.grains[i].size(); ++k)
      CHECK(s.grains[i].normal(k).dot(local) <= s.grains[i].offset(k));
    for (std::size_t j = i + 1; j < s.grains.size(); ++j) {
      const Overlap o = overlap(s.grains[i], Pose{s.centroids[i], {}}, s.grains[j], Pose{s.centroids[j], {}});
      CHECK(o.area <= 1e-12);
    }
  }
}

TEST_CASE("voronoi: statistics over seeds match MODEL.md", "[geometry][voronoi]") {
  // MODEL.md, checks on 400 cells: area std 0.245 ± 0.015 ℓ², 4–8 edges for ≈ 98.7 %, mean edge
  // count ≈ 5.8 (≈ 6 in the bulk). Averaged over 12 seeds the sampling error of each mean is about
  // a third of the tolerances used here (measured spread over 20 seeds: std ±0.008).
  const int seeds = 12;
  double area_std = 0.0, in_range = 0.0, edges = 0.0, bulk = 0.0, mean_area = 0.0;
  for (int k = 0; k < seeds; ++k) {
    const auto st = voronoi_stats(make_voronoi_sample({20, 20, 1.0, 100u + k}).value());
    area_std += st.area_std / seeds;
    in_range += st.fraction_4_to_8 / seeds;
    edges += st.mean_edges / seeds;
    bulk += st.mean_edges_bulk / seeds;
    mean_area += st.mean_area / seeds;
  }
  CHECK(mean_area == Approx(1.0).epsilon(1e-12));
  CHECK(std::abs(area_std - 0.245) <= 0.015);
  CHECK(std::abs(in_range - 0.987) <= 0.008);
  CHECK(std::abs(edges - 5.8) <= 0.05);
  CHECK(std::abs(bulk - 6.0) <= 0.06);
}

TEST_CASE("voronoi: the same seed gives bitwise the same polygons", "[geometry][voronoi]") {
  const auto a = make_voronoi_sample({20, 20, 1.0, 42}).value();
  const auto b = make_voronoi_sample({20, 20, 1.0, 42}).value();
  const auto c = make_voronoi_sample({20, 20, 1.0, 43}).value();
  REQUIRE(a.grains.size() == b.grains.size());
  bool same = true, differs = false;
  for (std::size_t i = 0; i < a.grains.size(); ++i) {
    same &= a.centroids[i] == b.centroids[i] && a.grains[i].vertices() == b.grains[i].vertices();
    differs |= a.centroids[i] != c.centroids[i];
  }
  CHECK(same);
  CHECK(differs);
}

TEST_CASE("voronoi: small and odd lattices, and bad definitions", "[geometry][voronoi]") {
  for (auto [nx, ny] : {std::pair{1, 1}, {1, 2}, {2, 1}, {1, 7}, {3, 2}}) {
    const auto s = make_voronoi_sample({nx, ny, 0.5, 9});
    REQUIRE(s.ok());
    double total = 0.0;
    for (const auto& g : s.value().grains) total += g.area();
    CHECK(total == Approx(nx * ny * 0.25).epsilon(1e-12));
  }
  CHECK_FALSE(make_voronoi_sample({0, 5, 1.0, 1}).ok());
  CHECK_FALSE(make_voronoi_sample({5, 5, -1.0, 1}).ok());
  CHECK_FALSE(make_voronoi_sample({5, 5, NAN, 1}).ok());
}
