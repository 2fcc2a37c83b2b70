// Measurements (sim/measure): the strain gauge against exact affine and rigid motions, Φ against an
// independent rasterisation of the grains, Z and n_s against a direct count.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "ratchet/sim/core/random.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/measure/packing.h"
#include "ratchet/sim/measure/strain.h"
#include "support/scenes.h"
#include "support/world.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {
/// A jittered lattice of centroids (like a Voronoi sample's), 12 × 12.
std::vector<Vec2> jittered_points(std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Vec2> p;
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i) p.emplace_back(i + rng.uniform(0.1, 0.9), j + rng.uniform(0.1, 0.9));
  return p;
}
}  // namespace

TEST_CASE("strain: an affine motion of the centroids comes back exactly", "[measure][strain]") {
  const std::vector<Vec2> x0 = jittered_points(3);
  const StrainGauge g = StrainGauge::create(x0, Vec2(6, 6), 5.0).value();
  REQUIRE(g.ids().size() > 50);
  REQUIRE(g.triangles().size() > 50);
  Mat2 F;
  F << 1.0 + 2e-3, 7e-4, -3e-4, 1.0 - 1.5e-3;
  const Vec2 c(6.0, 6.0), shift(0.3, -0.2);
  std::vector<Vec2> x(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) x[i] = c + shift + F * (x0[i] - c);
  const StrainReading r = g.measure(x);
  const Mat2 H = F - Mat2::Identity();
  CHECK((r.gradient - H).cwiseAbs().maxCoeff() < 1e-12);
  const Mat2 eps = 0.5 * (H + H.transpose());
  // γ = ε1 − ε2 = 2 sqrt(((εxx − εyy)/2)² + εxy²), ε_v = tr ε.
  const double gamma = 2.0 * std::hypot(0.5 * (eps(0, 0) - eps(1, 1)), eps(0, 1));
  CHECK(r.gamma == Approx(gamma).epsilon(1e-9));
  CHECK(r.volumetric == Approx(eps.trace()).epsilon(1e-9));
  CHECK(r.e1 >= r.e2);
  CHECK(r.e1 + r.e2 == Approx(eps.trace()).epsilon(1e-9));
}

TEST_CASE("strain: a rigid rotation gives a strain of second order in the angle", "[measure][strain]") {
  const std::vector<Vec2> x0 = jittered_points(5);
  const StrainGauge g = StrainGauge::create(x0, Vec2(6, 6), 5.0).value();
  for (const double theta : {1e-2, 1e-3}) {
    const Rot q = Rot::from_angle(theta);
    std::vector<Vec2> x(x0.size());
    for (std::size_t i = 0; i < x0.size(); ++i) x[i] = Vec2(6, 6) + q.apply(x0[i] - Vec2(6, 6));
    const StrainReading r = g.measure(x);
    INFO("theta " << theta);
    // ε = (cos θ − 1) I exactly: isotropic, γ = 0, ε_v = 2 (cos θ − 1) ≈ −θ².
    CHECK(std::abs(r.gamma) < 1e-12);
    CHECK(r.volumetric == Approx(2.0 * (std::cos(theta) - 1.0)).epsilon(1e-6));
    CHECK(std::abs(r.volumetric) < 1.01 * theta * theta);
    CHECK(r.rotation == Approx(std::sin(theta)).epsilon(1e-9));
  }
}

TEST_CASE("strain: the set is the centroids within the radius, and hull slivers are dropped",
          "[measure][strain]") {
  const std::vector<Vec2> x0 = jittered_points(7);
  const StrainGauge g = StrainGauge::create(x0, Vec2(6, 6), 4.0).value();
  for (std::size_t i = 0; i < x0.size(); ++i) {
    const bool inside = (x0[i] - Vec2(6, 6)).norm() <= 4.0;
    const bool in_set = std::find(g.ids().begin(), g.ids().end(), static_cast<int>(i)) != g.ids().end();
    CHECK(inside == in_set);
  }
  // Kept triangles lie inside the disc's convex hull and cover most of the disc, none a sliver on the hull.
  double area = 0.0;
  for (const auto& t : g.triangles())
    area += 0.5 * std::abs((x0[t[1]] - x0[t[0]]).x() * (x0[t[2]] - x0[t[0]]).y() -
                           (x0[t[1]] - x0[t[0]]).y() * (x0[t[2]] - x0[t[0]]).x());
  CHECK(area == Approx(g.area()).epsilon(1e-12));
  CHECK(g.area() > 0.75 * M_PI * 3.5 * 3.5);
  CHECK(g.area() < M_PI * 4.0 * 4.0);
  // Too few grains: a clear failure.
  const Result<StrainGauge> none = StrainGauge::create(x0, Vec2(100, 100), 1.0);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().find("at least 3") != std::string::npos);
}

TEST_CASE("packing: Φ equals the covered area of the box, rasterised independently", "[measure][packing]") {
  // Rectangles pressed into each other and into the walls: overlaps grain–grain and grain–wall.
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.45, 0.5)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(1.37, 0.52), Vec2::Zero(), 0.2));
  s.grains.push_back(grain(rectangle(0.8, 1.2), Vec2(0.9, 1.55), Vec2::Zero(), -0.4));
  wall(s, WallSide::kBottom) = fixed_wall(0.03);
  wall(s, WallSide::kTop) = fixed_wall(2.3);
  wall(s, WallSide::kLeft) = fixed_wall(0.0);
  wall(s, WallSide::kRight) = fixed_wall(2.0);
  World w = make_world(s);
  const PackingReading pk = measure_packing(w);
  // Rasterise: the fraction of the box's points covered by at least one grain.
  const int n = 1200;
  std::int64_t covered = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const Vec2 p(0.0 + 2.0 * (a + 0.5) / n, 0.03 + 2.27 * (b + 0.5) / n);
      bool in = false;
      for (int i = 0; i < w.grain_count() && !in; ++i) {
        const Vec2 q = Pose::from(w.position(i), w.angle(i)).to_body(p);
        const auto& v = w.shape(i).vertices();
        bool inside = true;
        for (std::size_t k = 0; k < v.size() && inside; ++k) {
          const Vec2 e = v[(k + 1) % v.size()] - v[k], d = q - v[k];
          inside = e.x() * d.y() - e.y() * d.x() >= 0.0;
        }
        in = inside;
      }
      covered += in;
    }
  }
  const double raster = static_cast<double>(covered) / (static_cast<double>(n) * n);
  CHECK(pk.overlap_area > 0.0);
  CHECK(pk.box_area == Approx(2.0 * 2.27).epsilon(1e-12));
  CHECK(pk.phi == Approx(raster).margin(2e-3));  // raster resolution: ~ perimeter × pixel / area
  CHECK(pk.grains == 3);
}

TEST_CASE("packing: Z and n_s count the grain–grain contacts", "[measure][packing]") {
  // The reference apart from the engine's contact list: every pair of grains clipped afresh at its
  // pose (a contact has an overlap area the law acts on: a kind with a reliable normal), and a
  // contact sliding when its elastic tangential force is at the Coulomb limit μ f_n (to rounding,
  // 1e-9 relative: the law clips the spring to that limit when it slides, and a sticking contact
  // of a settled packing is far inside it).
  SceneDef s = voronoi_box(6, 6, 2, 0.0);
  s.gravity = Vec2(0.0, -1e-3);
  World w = make_world(s);
  REQUIRE(w.advance(4000));
  const PackingReading pk = measure_packing(w);
  int contacts = 0;
  for (int i = 0; i < w.grain_count(); ++i)
    for (int j = i + 1; j < w.grain_count(); ++j) {
      const Overlap o = overlap(s.grains[i].shape, Pose::from(w.position(i), w.angle(i)), s.grains[j].shape,
                                Pose::from(w.position(j), w.angle(j)));
      contacts += o.area > 0.0 && (o.normal_is_reliable() || o.kind == OverlapKind::kDegenerate);
    }
  const double mu = s.friction->mu;
  int sliding = 0, at_limit = 0;
  w.for_each_contact([&](const ContactView& c) {
    if (c.wall >= 0) return;
    at_limit += std::abs(c.ft) >= mu * c.fn * (1.0 - 1e-9);
    sliding += c.sliding;
  });
  REQUIRE(contacts > 20);
  CHECK(pk.contacts == contacts);
  CHECK(pk.coordination == Approx(2.0 * contacts / 36.0).epsilon(1e-12));
  CHECK(at_limit > 0);
  CHECK(sliding == at_limit);
  CHECK(pk.sliding_fraction == Approx(static_cast<double>(at_limit) / contacts).epsilon(1e-12));
}
