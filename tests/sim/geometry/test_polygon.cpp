// ConvexPolygon: construction validates, and the mass properties match closed forms.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "ratchet/sim/geometry/polygon.h"

using namespace ratchet;

namespace {
std::vector<Vec2> square(double side, Vec2 at = Vec2::Zero()) {
  const double h = 0.5 * side;
  return {at + Vec2(-h, -h), at + Vec2(h, -h), at + Vec2(h, h), at + Vec2(-h, h)};
}
}  // namespace

TEST_CASE("polygon: a square's area, centroid, polar moment and radii", "[geometry][polygon]") {
  Vec2 c;
  auto p = ConvexPolygon::from_vertices(square(2.0, Vec2(3.0, -1.0)), &c);
  REQUIRE(p.ok());
  const ConvexPolygon& sq = p.value();
  // Exact in binary: all values below are sums of powers of two.
  CHECK(sq.area() == 4.0);
  CHECK(c == Vec2(3.0, -1.0));
  CHECK(sq.polar_moment() == Approx(4.0 * (4.0 + 4.0) / 12.0).epsilon(1e-15));  // A (a² + b²) / 12
  CHECK(sq.inertia(2.5) == Approx(2.5 * sq.polar_moment()).epsilon(1e-15));
  CHECK(sq.bounding_radius() == Approx(std::sqrt(2.0)).epsilon(1e-15));
  CHECK(sq.equivalent_radius() == Approx(std::sqrt(4.0 / std::numbers::pi)).epsilon(1e-15));
  for (int k = 0; k < 4; ++k) {
    CHECK(sq.normal(k).norm() == Approx(1.0).epsilon(1e-15));
    CHECK(sq.offset(k) == Approx(1.0).epsilon(1e-15));  // every edge line is 1 from the centroid
  }
}

TEST_CASE("polygon: a triangle's centroid and polar moment match the closed forms", "[geometry][polygon]") {
  // Right triangle with legs 3 and 4: centroid (1, 4/3); polar moment about the centroid
  // A (a² + b²) / 18 for legs a, b.
  const std::vector<Vec2> t = {{0, 0}, {3, 0}, {0, 4}};
  Vec2 c;
  auto p = ConvexPolygon::from_vertices(t, &c);
  REQUIRE(p.ok());
  CHECK(c.x() == Approx(1.0).epsilon(1e-15));
  CHECK(c.y() == Approx(4.0 / 3.0).epsilon(1e-15));
  CHECK(p.value().area() == Approx(6.0).epsilon(1e-15));
  CHECK(p.value().polar_moment() == Approx(6.0 * (9.0 + 16.0) / 18.0).epsilon(1e-14));
}

TEST_CASE("polygon: a regular n-gon's polar moment", "[geometry][polygon]") {
  // Regular n-gon of circumradius R: J = (n R⁴ / 4) sin(2π/n) (1 + 2cos²(π/n)) / 3 ... written as
  // A R² (1 + 2 cos²(π/n)) / 6 with A = (n/2) R² sin(2π/n).
  for (int n : {3, 5, 6, 7, 12, 64}) {
    std::vector<Vec2> v;
    const double R = 0.7;
    for (int k = 0; k < n; ++k) {
      const double t = 2.0 * std::numbers::pi * k / n;
      v.emplace_back(R * std::cos(t) + 10.0, R * std::sin(t) - 4.0);
    }
    auto p = ConvexPolygon::from_vertices(v);
    REQUIRE(p.ok());
    const double area = 0.5 * n * R * R * std::sin(2.0 * std::numbers::pi / n);
    const double cn = std::cos(std::numbers::pi / n);
    CHECK(p.value().area() == Approx(area).epsilon(1e-13));
    CHECK(p.value().polar_moment() == Approx(area * R * R * (1.0 + 2.0 * cn * cn) / 6.0).epsilon(1e-13));
    CHECK(p.value().bounding_radius() == Approx(R).epsilon(1e-12));
  }
}

TEST_CASE("polygon: construction refuses bad vertex lists with a reason", "[geometry][polygon]") {
  auto fails_with = [](std::vector<Vec2> v, const char* word) {
    auto p = ConvexPolygon::from_vertices(v);
    INFO("expected an error containing '" << word << "', got '" << p.error() << "'");
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().find(word) != std::string::npos);
  };
  fails_with({{0, 0}, {1, 0}}, "at least 3");
  fails_with({{0, 0}, {1, 0}, {0, NAN}}, "non-finite");
  fails_with({{0, 0}, {1, 0}, {0, INFINITY}}, "non-finite");
  fails_with({{0, 0}, {0, 1}, {1, 1}, {1, 0}}, "clockwise");
  fails_with({{0, 0}, {1, 0}, {1, 0}, {0, 1}}, "repeat");
  fails_with({{0, 0}, {0.5, 0}, {1, 0}, {0, 1}}, "collinear");
  fails_with({{0, 0}, {2, 0}, {1, 0.2}, {2, 2}, {0, 2}}, "not convex at vertex 2 (from 0)");
  fails_with({{0, 0}, {1, 0}, {2, 0}}, "area");
  // Finite vertices whose area (1e400) and moment of inertia are not numbers; 1e70 still is.
  fails_with({{-1e200, -1e200}, {1e200, -1e200}, {1e200, 1e200}, {-1e200, 1e200}}, "too large");
  const std::vector<Vec2> large = {{-1e70, -1e70}, {1e70, -1e70}, {1e70, 1e70}, {-1e70, 1e70}};
  CHECK(ConvexPolygon::from_vertices(large).ok());
  // A pentagram turns left at every vertex but winds twice.
  std::vector<Vec2> star;
  for (int k = 0; k < 5; ++k) {
    const double t = 2.0 * std::numbers::pi * (2 * k) / 5;
    star.emplace_back(std::cos(t), std::sin(t));
  }
  fails_with(star, "winds");
  std::vector<Vec2> many;
  for (int k = 0; k < ConvexPolygon::kMaxVertices + 1; ++k) {
    const double t = 2.0 * std::numbers::pi * k / (ConvexPolygon::kMaxVertices + 1);
    many.emplace_back(std::cos(t), std::sin(t));
  }
  fails_with(many, "at most");
}

TEST_CASE("polygon: near-degenerate but valid grains are accepted", "[geometry][polygon]") {
  // An edge of length 1e-9 (a chamfered corner) and an interior angle of 179.9999°.
  const double e = 1e-9 / std::sqrt(2.0);
  CHECK(ConvexPolygon::from_vertices(std::vector<Vec2>{{0, 0}, {1 - e, 0}, {1, e}, {1, 1}, {0, 1}}).ok());
  const double rise = 0.5 * std::tan(0.5 * (180.0 - 179.9999) * std::numbers::pi / 180.0);
  CHECK(
      ConvexPolygon::from_vertices(std::vector<Vec2>{{0, 0}, {1, 0}, {1, 1}, {0.5, 1 + rise}, {0, 1}}).ok());
}

TEST_CASE("polygon: the lanes hold the vertices (zero beyond the last) and the edges (repeated)",
          "[geometry][polygon]") {
  // The vector overlap paths load whole registers from the lanes: vertex padding 0 keeps b's
  // spare lanes finite; the repeated edges let the small path index line f + j without a
  // wrap-around and take a maximum over a register without masking its spare lanes.
  for (int n : {3, 4, 5, 7, 8, 9, 16, 17}) {
    std::vector<Vec2> v;
    for (int k = 0; k < n; ++k) {
      const double t = 2.0 * std::numbers::pi * (k + 0.3) / n;
      v.emplace_back(0.6 * std::cos(t) + 2.0, 0.45 * std::sin(t) - 1.0);
    }
    auto p = ConvexPolygon::from_vertices(v);
    REQUIRE(p.ok());
    const ConvexPolygon& g = p.value();
    CHECK(g.size() == n);
    const ConvexPolygon::Lanes& l = g.lanes();
    const bool held = n <= ConvexPolygon::kLaneCount;
    for (int k = 0; k < ConvexPolygon::kLaneCount; ++k) {
      INFO("n = " << n << ", lane " << k);
      const bool in = held && k < n;
      CHECK(l.vx[k] == (in ? g.vertex(k).x() : 0.0));
      CHECK(l.vy[k] == (in ? g.vertex(k).y() : 0.0));
      // Edge lanes from n on repeat the edges: lane k holds edge k mod n.
      CHECK(l.nx[k] == (held ? g.normal(k % n).x() : 0.0));
      CHECK(l.ny[k] == (held ? g.normal(k % n).y() : 0.0));
      CHECK(l.off[k] == (held ? g.offset(k % n) : 0.0));
    }
  }
}
