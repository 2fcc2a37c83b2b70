// Overlap of convex grains against CGAL's exact kernel: realistic pairs and the hard cases.
//
// Tolerances: on realistic pairs (overlap area 1e-4–1e-2 ℓ²) a clipper in doubles is accurate to a
// few ulps of the polygon size, so 1e-9 relative area and 1e-9 ℓ centroid leave three orders of
// margin while still failing on any wrong vertex. On the hard cases the area must be within
// 1e-14 ℓ² absolute: about 50 ulps of 1 ℓ², the rounding of the body-frame transform.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "geometry/overlap_internal.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/geometry/pair_set.h"
#include "support/exact_overlap.h"
#include "support/fpe.h"
#include "support/same_overlap.h"

using namespace ratchet;
using ratchet::testing::bitwise_same;
using ratchet::testing::exact_overlap;
using ratchet::testing::trapped;

namespace {

ConvexPolygon make(const std::vector<Vec2>& v) {
  auto p = ConvexPolygon::from_vertices(v);
  REQUIRE(p.ok());
  return std::move(p).value();
}

ConvexPolygon box(double w, double h) {
  return make({{-0.5 * w, -0.5 * h}, {0.5 * w, -0.5 * h}, {0.5 * w, 0.5 * h}, {-0.5 * w, 0.5 * h}});
}

bool finite(const Overlap& o) {
  return std::isfinite(o.area) && o.centroid.allFinite() && o.normal.allFinite() && o.tangent.allFinite();
}

// What a hard case may report.
struct Expect {
  std::vector<OverlapKind> kinds;  // acceptable kinds
  Vec2 normal = Vec2::Zero();      // for (a, b) when the kind is reliable; zero = do not check
};

// The kinds an overlap whose exact area is `area` may take: a contact where the area stands 64
// times above what the arithmetic resolves (OverlapTolerance::kArea s², s the larger bounding
// radius); below that, rounding may also make it touching or separate.
std::vector<OverlapKind> kinds_by_area(double area, const ConvexPolygon& a, const ConvexPolygon& b) {
  const double s = std::max(a.bounding_radius(), b.bounding_radius());
  if (area > 64.0 * OverlapTolerance::kArea * s * s) return {OverlapKind::kContact};
  return {OverlapKind::kContact, OverlapKind::kTouching, OverlapKind::kSeparate};
}

void check_case(const std::string& name, const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                const Pose& pb, const Expect& expect) {
  for (int order = 0; order < 2; ++order) {
    const bool swap = order == 1;
    const ConvexPolygon& p = swap ? b : a;
    const ConvexPolygon& q = swap ? a : b;
    const Pose& pp = swap ? pb : pa;
    const Pose& pq = swap ? pa : pb;
    INFO(name << (swap ? " (b, a)" : " (a, b)"));
    const Overlap o = trapped([&] { return overlap(p, pp, q, pq); });
    CHECK(bitwise_same(o, overlap_scalar(p, pp, q, pq)));  // whichever path overlap() took
    const auto ex = exact_overlap(p, pp, q, pq);
    INFO("kind " << to_string(o.kind) << ", area " << o.area << " vs exact " << ex.area << ", crossings "
                 << o.crossings << " vs exact " << ex.crossings
                 << (ex.shared_boundary ? " (shared boundary)" : ""));
    REQUIRE(finite(o));
    CHECK(std::abs(o.area - ex.area) <= 1e-14);
    CHECK(std::abs(o.normal.norm() - 1.0) <= 1e-12);
    CHECK(std::abs(o.normal.dot(o.tangent)) <= 1e-15);
    bool kind_ok = false;
    for (OverlapKind k : expect.kinds) kind_ok |= (k == o.kind);
    CHECK(kind_ok);
    if (o.normal_is_reliable()) {
      // "Right" means: the crossing count of the exact overlap, and the expected normal.
      if (!ex.shared_boundary) CHECK(o.crossings == ex.crossings);
      if (expect.normal != Vec2::Zero()) {
        const Vec2 n = swap ? Vec2(-expect.normal) : expect.normal;
        CHECK((o.normal - n).norm() <= 1e-6);
      }
    } else if (o.kind == OverlapKind::kContainment || o.kind == OverlapKind::kDegenerate) {
      // The documented fallback: from b's centroid towards a's.
      const Vec2 d = pp.r - pq.r;
      const Vec2 fallback = d.norm() > 0.0 ? Vec2(d.normalized()) : Vec2(1.0, 0.0);
      CHECK((o.normal - fallback).norm() <= 1e-12);
    }
  }
}

using K = OverlapKind;

}  // namespace

TEST_CASE("overlap: realistic Voronoi pairs match the exact kernel", "[geometry][overlap]") {
  auto sample = make_voronoi_sample({20, 20, 1.0, 3}).value();
  for (double turn : {0.0, 3.0 * std::numbers::pi / 180.0}) {
    PairSetDef def;
    def.count = 300;
    def.max_turn = turn;
    const auto pairs = make_pair_set(sample, def);
    REQUIRE(pairs.size() >= 250);
    for (const auto& pr : pairs) {
      const ConvexPolygon& a = sample.grains[pr.a];
      const ConvexPolygon& b = sample.grains[pr.b];
      INFO("pair " << pr.a << "-" << pr.b << " turn " << turn << " depth " << pr.depth);
      const Overlap o = trapped([&] { return overlap(a, pr.pa, b, pr.pb); });
      CHECK(bitwise_same(o, overlap_scalar(a, pr.pa, b, pr.pb)));
      const auto ex = exact_overlap(a, pr.pa, b, pr.pb);
      REQUIRE(!ex.empty);
      CHECK(o.kind == K::kContact);
      CHECK(std::abs(o.area - ex.area) <= 1e-9 * ex.area);
      CHECK((o.centroid - ex.centroid).norm() <= 1e-9);
      CHECK(o.crossings == ex.crossings);
      CHECK(o.normal.dot(pr.pa.r - pr.pb.r) > 0.0);  // MODEL.md: n·(r_i − r_j) > 0
      // The same pair from the other side: same area, opposite normal.
      const Overlap r = overlap(b, pr.pb, a, pr.pa);
      CHECK(std::abs(r.area - o.area) <= 1e-9 * ex.area);
      CHECK((r.normal + o.normal).norm() <= 1e-9);
    }
  }
}

TEST_CASE("overlap: realistic pairs far from the origin", "[geometry][overlap][hard]") {
  auto sample = make_voronoi_sample({20, 20, 1.0, 5}).value();
  PairSetDef def;
  def.count = 100;
  def.offset = Vec2(1e6, -1e6);
  for (const auto& pr : make_pair_set(sample, def)) {
    check_case("offset 1e6, pair " + std::to_string(pr.a) + "-" + std::to_string(pr.b), sample.grains[pr.a],
               pr.pa, sample.grains[pr.b], pr.pb, {{K::kContact}, Vec2::Zero()});
    const auto ex = exact_overlap(sample.grains[pr.a], pr.pa, sample.grains[pr.b], pr.pb);
    const Overlap o = overlap(sample.grains[pr.a], pr.pa, sample.grains[pr.b], pr.pb);
    CHECK((o.centroid - ex.centroid).norm() <= 1e-9);
  }
}

TEST_CASE("overlap: parallel edges touching within rounding", "[geometry][overlap][hard]") {
  const ConvexPolygon s = box(1.0, 1.0);
  for (double angle : {0.0, std::numbers::pi / 7.0, 1.0, 2.5}) {
    const Pose pa = Pose::from(Vec2(0.1, 0.2), angle);
    const Pose pb = Pose::from(pa.r + pa.q.apply(Vec2(1.0, 0.3)), angle);
    check_case("parallel touching, angle " + std::to_string(angle), s, pa, s, pb,
               {{K::kSeparate, K::kTouching}, Vec2::Zero()});
  }
}

TEST_CASE("overlap: touching edges turned by tiny angles", "[geometry][overlap][hard]") {
  const ConvexPolygon s = box(1.0, 1.0);
  for (double theta : {1e-12, 1e-9, 1e-6}) {
    // b's left face touches a's right face at its midpoint and is turned about b's centroid, so its
    // lower half dips into a: a thin triangle with two crossings on x = 0.5.
    const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
    const Pose pb = Pose::from(Vec2(1.0, 0.0), theta);
    check_case("turned by " + std::to_string(theta), s, pa, s, pb, {{K::kContact}, Vec2(-1.0, 0.0)});
    const Pose pc = Pose::from(Vec2(1.0, 0.0), -theta);
    check_case("turned by -" + std::to_string(theta), s, pa, s, pc, {{K::kContact}, Vec2(-1.0, 0.0)});
  }
}

TEST_CASE("overlap: a vertex exactly on an edge", "[geometry][overlap][hard]") {
  const ConvexPolygon s = box(1.0, 1.0);
  const ConvexPolygon diamond = make({{0.5, 0.0}, {0.0, 0.5}, {-0.5, 0.0}, {0.0, -0.5}});
  const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
  // The diamond's bottom vertex rests on a's top edge: no area.
  check_case("vertex touching an edge", s, pa, diamond, Pose::from(Vec2(0.0, 1.0), 0.0),
             {{K::kSeparate, K::kTouching}, Vec2::Zero()});
  // The diamond overlaps a's top-right corner with its bottom vertex exactly on a's right edge:
  // the overlap is the triangle (0.25, 0.5), (0.5, 0.5), (0.5, 0.25), crossings at its two ends.
  const Vec2 n = Vec2(-1.0, -1.0).normalized();
  check_case("vertex on an edge inside the overlap", s, pa, diamond, Pose::from(Vec2(0.5, 0.75), 0.0),
             {{K::kContact}, n});
}

TEST_CASE("overlap: identical polygons and containment", "[geometry][overlap][hard]") {
  auto sample = make_voronoi_sample({4, 4, 1.0, 11}).value();
  const ConvexPolygon& g = sample.grains[5];
  for (double angle : {0.0, 0.3}) {
    const Pose p = Pose::from(Vec2(2.0, 3.0), angle);
    check_case("identical", g, p, g, p, {{K::kContainment}, Vec2::Zero()});
  }
  const ConvexPolygon big = box(2.0, 2.0), small = box(0.5, 0.5);
  const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
  check_case("inside, not touching", big, pa, small, Pose::from(Vec2(0.1, -0.2), 0.4),
             {{K::kContainment}, Vec2::Zero()});
  // Flush with the right edge (x = 1): the small box's right face lies on the big one's.
  check_case("inside, touching an edge", big, pa, small, Pose::from(Vec2(0.75, 0.1), 0.0),
             {{K::kContainment}, Vec2::Zero()});
  check_case("inside, touching an edge, turned frame", big, Pose::from(Vec2(0.3, 0.1), 0.7), small,
             Pose::from(Vec2(0.3, 0.1) + Rot::from_angle(0.7).apply(Vec2(0.75, 0.1)), 0.7),
             {{K::kContainment}, Vec2::Zero()});
  check_case("inside, at a corner", big, pa, small, Pose::from(Vec2(0.75, 0.75), 0.0),
             {{K::kContainment}, Vec2::Zero()});
}

TEST_CASE("overlap: very shallow overlaps", "[geometry][overlap][hard]") {
  const ConvexPolygon s = box(1.0, 1.0);
  const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
  const ConvexPolygon narrow = box(1.0, 0.6);
  for (double depth : {1e-6, 1e-9, 1e-12, 1e-15}) {
    // Face to face, b's face (y in [−0.2, 0.4]) inside a's: a 0.6 × depth strip whose chord runs
    // exactly along x = 0.5. A strip below the arithmetic's resolution (1e-15 × 0.6 ℓ²) may be
    // reported as touching.
    const Pose pb = Pose::from(Vec2(1.0 - depth, 0.1), 0.0);
    std::vector<K> kinds = {K::kContact};
    if (depth < 1e-14) kinds.push_back(K::kTouching);
    check_case("depth " + std::to_string(depth), s, pa, narrow, pb, {kinds, Vec2(-1.0, 0.0)});
  }
  // The same depths on a realistic Voronoi pair, along the centroid line.
  auto sample = make_voronoi_sample({20, 20, 1.0, 9}).value();
  PairSetDef def;
  def.count = 12;
  for (const auto& pr : make_pair_set(sample, def))
    for (double depth : {1e-6, 1e-9, 1e-12, 1e-15}) {
      const Vec2 dir = (pr.pb.r - pr.pa.r).normalized();
      // Back off to a depth `depth` (scaled from the pair's depth; the shape of the overlap stays).
      const Pose pb{pr.pb.r + (pr.depth - depth) * dir, pr.pb.q};
      const ConvexPolygon &a = sample.grains[pr.a], &b = sample.grains[pr.b];
      const std::vector<K> kinds = kinds_by_area(exact_overlap(a, pr.pa, b, pb).area, a, b);
      if (depth >= 1e-12) CHECK(kinds.size() == 1);  // (these are contacts for certain)
      check_case("Voronoi pair at depth " + std::to_string(depth), a, pr.pa, b, pb, {kinds, Vec2::Zero()});
    }
}

TEST_CASE("overlap: an edge of length 1e-9", "[geometry][overlap][hard]") {
  // A unit square with its top-right corner chamfered by an edge of length 1e-9.
  const double e = 1e-9 / std::sqrt(2.0);
  const ConvexPolygon c = make({{0, 0}, {1, 0}, {1, 1 - e}, {1 - e, 1}, {0, 1}});
  const ConvexPolygon s = box(0.5, 0.5);
  // Corner of c inside s, diagonally: the tiny edge lies inside the overlap.
  const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
  const Pose pb = Pose::from(Vec2(0.5 + 0.25 - 1e-3, 0.5 + 0.25 - 2e-3), 0.0);
  check_case("tiny edge inside the overlap", c, pa, s, pb, {{K::kContact}, Vec2::Zero()});
  // The tiny edge itself pressed by a face turned to match it (45°).
  // The chamfer line lies 5e-10 inside the corner along the diagonal; the face goes 8e-10 in.
  const Vec2 diag = Vec2(1.0, 1.0).normalized();
  const Pose pd = Pose::from(pa.r + Vec2(0.5, 0.5) + (0.25 - 8e-10) * diag, std::numbers::pi / 4);
  check_case("tiny edge pressed by a face", c, pa, s, pd,
             {kinds_by_area(exact_overlap(c, pa, s, pd).area, c, s), Vec2(-1.0, -1.0).normalized()});
}

TEST_CASE("overlap: an interior angle of 179.9999 degrees", "[geometry][overlap][hard]") {
  const double rise = 0.5 * std::tan(0.5 * (180.0 - 179.9999) * std::numbers::pi / 180.0);
  const ConvexPolygon h = make({{0, 0}, {1, 0}, {1, 1}, {0.5, 1 + rise}, {0, 1}});
  const ConvexPolygon s = box(0.6, 0.6);
  const Pose pa = Pose::from(Vec2(0.0, 0.0), 0.0);
  for (double depth : {1e-3, 1e-7}) {
    // A face pressed down across the nearly straight vertex (h's body frame is centred, so place b
    // by the vertex's position in it).
    const Vec2 apex = h.vertex(3);
    const Pose pb = Pose::from(Vec2(apex.x(), apex.y() + 0.3 - depth), 0.0);
    check_case("179.9999 deg, depth " + std::to_string(depth), h, pa, s, pb,
               {{K::kContact}, Vec2(0.0, -1.0)});
  }
}

TEST_CASE("overlap: separate polygons and bounding circles", "[geometry][overlap]") {
  const ConvexPolygon s = box(1.0, 1.0);
  const Overlap far = overlap(s, Pose::from(Vec2(0, 0), 0), s, Pose::from(Vec2(3, 0), 0));
  CHECK(far.kind == K::kSeparate);
  CHECK(far.area == 0.0);
  // Within the bounding circles but separated (corner to corner, turned).
  const Overlap near = overlap(s, Pose::from(Vec2(0, 0), 0), s, Pose::from(Vec2(1.2, 1.2), 0.2));
  CHECK(near.kind == K::kSeparate);
  CHECK(near.area == 0.0);
}

namespace {
// The distance between two separate convex polygons: the least vertex-to-edge distance of either
// to the other (brute force, in world coordinates; rounding ~1e-16).
double brute_distance(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  auto world = [](const ConvexPolygon& p, const Pose& q) {
    std::vector<Vec2> v;
    for (int k = 0; k < p.size(); ++k) v.push_back(q.to_world(p.vertex(k)));
    return v;
  };
  auto point_segment = [](const Vec2& x, const Vec2& s0, const Vec2& s1) {
    const Vec2 e = s1 - s0;
    const double t = std::clamp((x - s0).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (x - (s0 + t * e)).norm();
  };
  const auto va = world(a, pa), vb = world(b, pb);
  double d = std::numeric_limits<double>::infinity();
  for (const auto* pair : {&va, &vb}) {
    const auto& from = *pair;
    const auto& to = pair == &va ? vb : va;
    for (const Vec2& x : from)
      for (std::size_t k = 0; k < to.size(); ++k)
        d = std::min(d, point_segment(x, to[k], to[(k + 1) % to.size()]));
  }
  return d;
}
}  // namespace

TEST_CASE("separation bound: never more than the distance, and found across facing edges",
          "[geometry][separation]") {
  // Realistic overlapping pairs: no clearance. The same pairs drawn apart along the centre line
  // by 1e-9 … 0.1 ℓ (and turned): the bound may not exceed the true distance (brute force,
  // rounding ~1e-16, so 1e-14 of slack covers it), and for neighbouring cells, whose shared edge
  // faces across the centre line, it should find most of the distance.
  auto sample = make_voronoi_sample({20, 20, 1.0, 5}).value();
  PairSetDef def;
  def.count = 400;
  const auto pairs = make_pair_set(sample, def);
  REQUIRE(pairs.size() >= 350);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> turn(-0.3, 0.3);
  int found = 0, apart = 0;
  for (const auto& pr : pairs) {
    const ConvexPolygon& a = sample.grains[pr.a];
    const ConvexPolygon& b = sample.grains[pr.b];
    CHECK(separation_bound(a, pr.pa, b, pr.pb) == 0.0);
    for (double gap : {1e-9, 1e-6, 1e-3, 0.1}) {
      // Move b away until the distance is about `gap` (the overlap depth is ≤ 1 % of the size).
      const Vec2 u = (pr.pb.r - pr.pa.r).normalized();
      Pose pb = pr.pb;
      pb.q = Rot::from_angle(std::atan2(pb.q.s, pb.q.c) + (gap > 1e-3 ? turn(rng) : 0.0));
      double step = 0.05;
      pb.r = pr.pb.r + step * u;
      while (overlap(a, pr.pa, b, pb).area > 0.0) pb.r += step * u;
      const double d = brute_distance(a, pr.pa, b, pb);
      pb.r += (gap - d) * u;  // about `gap` now (the centre line is not the normal: not exactly)
      const double dist = brute_distance(a, pr.pa, b, pb);
      if (!(overlap(a, pr.pa, b, pb).area == 0.0)) continue;
      ++apart;
      const double bound = separation_bound(a, pr.pa, b, pb);
      const double back = separation_bound(b, pb, a, pr.pa);
      INFO("pair " << pr.a << "-" << pr.b << " gap " << gap << " distance " << dist << " bound " << bound);
      CHECK(bound >= 0.0);
      CHECK(bound <= dist + 1e-14);
      CHECK(back <= dist + 1e-14);
      found += bound >= 0.5 * dist;
    }
  }
  CHECK(apart >= 4 * 350 * 9 / 10);
  CHECK(found >= apart * 8 / 10);
  // Far apart, any orientation: still a lower bound; NaN gives 0.
  const ConvexPolygon s = box(1.0, 1.0);
  const Pose p0 = Pose::from(Vec2(0, 0), 0.0);
  for (int k = 0; k < 200; ++k) {
    const Pose p1 = Pose::from(Vec2(1.3 + 0.01 * k, 0.02 * k - 2.0), turn(rng) * 5.0);
    CHECK(separation_bound(s, p0, s, p1) <= brute_distance(s, p0, s, p1) + 1e-14);
  }
  CHECK(separation_bound(s, p0, s, Pose::from(Vec2(std::nan(""), 0.0), 0.0)) == 0.0);
}

TEST_CASE("overlap: a grain against a wall", "[geometry][overlap][wall]") {
  const ConvexPolygon s = box(1.0, 2.0);
  const HalfPlane floor{Vec2(0.0, 1.0), 0.0};  // solid below y = 0
  // Upright box resting 0.01 deep: strip 1 × 0.01, centroid 0.005 below the wall line.
  const Pose p = Pose::from(Vec2(3.0, 1.0 - 0.01), 0.0);
  const Overlap o = trapped([&] { return overlap(s, p, floor); });
  CHECK(o.kind == K::kContact);
  CHECK(o.area == Approx(0.01).epsilon(1e-12));
  CHECK((p.r + o.centroid - Vec2(3.0, -0.005)).norm() <= 1e-12);
  CHECK(o.normal == Vec2(0.0, 1.0));
  CHECK(o.chain_count == 1);
  CHECK(o.chord_length() == Approx(1.0).epsilon(1e-12));
  // R₋₉₀(end − start) is the wall normal, as for grain pairs.
  CHECK((perp_cw(o.chains[0].end - o.chains[0].start).normalized() - o.normal).norm() <= 1e-12);
  // Turned by 45° about its centroid, a corner dips d deep: a right isosceles triangle of area d².
  const ConvexPolygon q = box(1.0, 1.0);
  const double d = 0.02;
  const Pose pq = Pose::from(Vec2(0.0, std::sqrt(0.5) - d), std::numbers::pi / 4);
  const Overlap t = overlap(q, pq, floor);
  CHECK(t.kind == K::kContact);
  CHECK(t.area == Approx(d * d).epsilon(1e-10));
  CHECK((pq.r + t.centroid - Vec2(0.0, -d / 3.0)).norm() <= 1e-12);  // a third of the way from the base
  // A wall on the right (solid x ≥ 5), normal pointing left, into the box.
  const HalfPlane right{Vec2(-1.0, 0.0), -5.0};
  const Overlap w = overlap(s, Pose::from(Vec2(4.6, 0.0), 0.0), right);
  CHECK(w.area == Approx(0.1 * 2.0).epsilon(1e-12));
  CHECK(w.normal == Vec2(-1.0, 0.0));
  CHECK(overlap(s, Pose::from(Vec2(3.0, 1.5), 0.0), floor).kind == K::kSeparate);
}

TEST_CASE("overlap: grains against walls, the common-case path against the general clip and the exact kernel",
          "[geometry][overlap][wall]") {
  // overlap(grain, wall) takes a path of its own for a polygon cut by the wall line into one run
  // of vertices in the solid, and the general clip otherwise. Voronoi grains at random angles
  // against the four walls, from clear of the wall to wholly inside it: every result bitwise the
  // general clip's; the area within 1e-14 and the centroid within 1e-12 of the exact overlap with
  // the solid (a box of side 40 whose edge is the wall line); a partial overlap has one chain of
  // two crossings, whose end minus start turned by −90° is the wall normal.
  const auto sample = make_voronoi_sample({6, 6, 1.0, 9}).value();
  const double side = 40.0;
  const ConvexPolygon solid = box(side, side);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> turn(-3.2, 3.2), depth(-0.2, 1.3), along(-2.0, 2.0);
  int compared = 0, partial = 0, inside = 0, lanes = 0;
  for (int w = 0; w < 4; ++w) {
    const Vec2 normal = w == 0   ? Vec2(0.0, 1.0)
                        : w == 1 ? Vec2(0.0, -1.0)
                        : w == 2 ? Vec2(1.0, 0.0)
                                 : Vec2(-1.0, 0.0);
    const double offset = w % 2 == 0 ? 0.5 : -0.5;  // the solid {normal·x ≤ offset}
    const HalfPlane wall{normal, offset};
    // The solid as a polygon: its edge facing the box on the wall line.
    const Pose solid_pose{normal * (offset - 0.5 * side), Rot::from_angle(0.0)};
    for (const ConvexPolygon& g : sample.grains) {
      for (int k = 0; k < 12; ++k) {
        const double r = g.bounding_radius();
        const Vec2 at = normal * (offset + r - depth(rng) * 2.0 * r) + perp(normal) * along(rng);
        const Pose pg = Pose::from(at, turn(rng));
        const Overlap o = trapped([&] { return overlap(g, pg, wall); });
        INFO("wall " << w << " grain of " << g.size() << " vertices, kind " << to_string(o.kind));
        const Overlap general = overlap_detail::overlap_wall_general(g, pg, wall);
        REQUIRE(bitwise_same(o, general));
        Overlap in_lanes;
        if (overlap_detail::overlap_wall_lanes(g, pg, wall, in_lanes)) {
          REQUIRE(bitwise_same(in_lanes, general));  // the AVX2 path, when this processor has it
          ++lanes;
        }
        const auto ex = exact_overlap(g, pg, solid, solid_pose);
        CHECK(std::abs(o.area - ex.area) <= 1e-14);
        if (ex.area > 1e-12) CHECK((o.centroid - ex.centroid).norm() <= 1e-12);
        CHECK(o.normal == normal);
        if (o.kind == K::kContact) {
          ++partial;
          CHECK(o.crossings == 2);
          CHECK((perp_cw(o.chains[0].end - o.chains[0].start).normalized() - normal).norm() <= 1e-9);
        }
        inside += o.kind == K::kContainment;
        ++compared;
      }
    }
  }
  CHECK(compared == 4 * 36 * 12);
  CHECK(partial > compared / 3);
  CHECK(inside > 0);
  // The AVX2 path takes the grains within reach of the wall but clear of the solid, and those
  // with one or two vertices in it: a third of these placements (549 of 1728 when written).
  if (overlap_detail::avx2_enabled()) CHECK(lanes > compared / 4);
}

TEST_CASE("overlap: the same input gives bitwise the same result", "[geometry][overlap]") {
  auto sample = make_voronoi_sample({20, 20, 1.0, 2}).value();
  PairSetDef def;
  def.count = 50;
  for (const auto& pr : make_pair_set(sample, def)) {
    const Overlap x = overlap(sample.grains[pr.a], pr.pa, sample.grains[pr.b], pr.pb);
    const Overlap y = overlap(sample.grains[pr.a], pr.pa, sample.grains[pr.b], pr.pb);
    CHECK(x.area == y.area);
    CHECK(x.centroid == y.centroid);
    CHECK(x.normal == y.normal);
  }
}

TEST_CASE("characteristic length: the formula and its wall limit", "[geometry]") {
  CHECK(characteristic_length(1.0, 1.0) == 2.0);
  CHECK(characteristic_length(0.5, 2.0) == Approx(4.0 * 0.5 * 2.0 / 2.5));
  CHECK(characteristic_length(0.6, 1e12) == Approx(characteristic_length_wall(0.6)).epsilon(1e-11));
}

TEST_CASE("overlap: regression, the first line tried does not cut", "[geometry][overlap][regression]") {
  // Found by the fuzzer: a thin triangle centred on a quadrilateral, poking out of it on one side
  // only. The edge tried first does not cut, and the box of the clipped polygon must not be used
  // before any line has cut.
  const ConvexPolygon a = make({{0.060337713589639179, -0.0015875072601539096},
                                {-0.026257093101770906, 0.032483303167811083},
                                {-0.031644043766344297, 0.025570034036939387},
                                {-0.02905600236390584, -0.032379310444953159}});
  const ConvexPolygon b = make({{0.032492154839969083, -0.005252859593661242},
                                {0.032492099349713664, -0.005178367832622083},
                                {-0.064984254189682761, 0.010431227426283328}});
  const Pose p = Pose::from(Vec2(999998.0, -1000002.0), 0.0);
  check_case("thin triangle poking out", a, p, b, p, {{K::kContact, K::kMultiCrossing}, Vec2::Zero()});
  const auto ex = exact_overlap(a, p, b, p);
  CHECK(ex.crossings == 2);
}

namespace {

// The realistic pairs of the samples with these seeds (1000 each), each in `variants` of these
// placements: 0 as it is; 1 pushed up to 30 % of its size deeper or pulled back; 2 moved and turned
// by up to ±0.5 rad (containment, many crossings); 3 merely near (separate, touching); 4 far from
// the origin. f(a, pa, b, pb, what) gets each, `what` naming it for a failure message.
template <class F>
void for_each_varied_pair(std::initializer_list<std::uint64_t> seeds, int variants, std::uint64_t rng_seed,
                          F&& f) {
  std::mt19937_64 rng(rng_seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::uint64_t seed : seeds) {
    auto sample = make_voronoi_sample({20, 20, 1.0, seed}).value();
    PairSetDef def;
    def.count = 1000;
    for (const auto& pr : make_pair_set(sample, def)) {
      const ConvexPolygon& a = sample.grains[pr.a];
      const ConvexPolygon& b = sample.grains[pr.b];
      const double size = std::sqrt(0.5 * (a.area() + b.area()));
      const Vec2 away = (pr.pa.r - pr.pb.r).normalized();
      for (int variant = 0; variant < variants; ++variant) {
        Pose pa = pr.pa, pb = pr.pb;
        if (variant == 1) pb.r += 0.3 * size * u(rng) * away;
        if (variant == 2) pb = Pose::from(pb.r + 0.05 * size * Vec2(u(rng), u(rng)), 0.5 * u(rng));
        if (variant == 3) pb.r -= (0.001 + 0.01 * std::abs(u(rng))) * size * away;
        if (variant == 4) pa.r += Vec2(1e6, -1e6), pb.r += Vec2(1e6, -1e6);
        const std::string what = "seed " + std::to_string(seed) + " pair " + std::to_string(pr.a) + "-" +
                                 std::to_string(pr.b) + " variant " + std::to_string(variant);
        f(a, pa, b, pb, what);
      }
    }
  }
}

// f(p, pp, q, pq, swap) for the pair as given (swap 0) and with its polygons swapped (swap 1).
template <class F>
void both_orders(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb, F&& f) {
  for (int swap = 0; swap < 2; ++swap) f(swap ? b : a, swap ? pb : pa, swap ? a : b, swap ? pa : pb, swap);
}

}  // namespace

TEST_CASE("overlap: the small-polygon tables give inside_run and one_chain for every mask",
          "[geometry][overlap][simd]") {
  // The vector paths read a clip's inside run and a polygon's one chain from tables for 3 to 8
  // vertices; every mask they may look up must give what the bit work gives.
  long checked = 0;
  for (int n = 3; n <= 8; ++n)
    for (unsigned m = 0; m < (1u << n); ++m) {
      INFO("n = " << n << ", mask " << m);
      if (m != 0 && m + 1 != (1u << n)) {
        const overlap_detail::InsideRun r = overlap_detail::inside_run(m, n),
                                        t = overlap_detail::inside_run_small(m, n);
        CHECK(t.single == r.single);
        CHECK(t.enter == r.enter);
        CHECK(t.leave == r.leave);
        CHECK(t.run == r.run);
        ++checked;
      }
      int s0 = -1, e0 = -1, s1 = -2, e1 = -2;
      const bool one = overlap_detail::one_chain(m, n, s0, e0);
      CHECK(overlap_detail::one_chain_small(m, n, s1, e1) == one);
      CHECK(s1 == s0);
      CHECK(e1 == e0);
    }
  CHECK(checked == 6 + 14 + 30 + 62 + 126 + 254);
  // A single run is read as one: vertices 1 and 2 of a pentagon outside.
  const overlap_detail::InsideRun r = overlap_detail::inside_run_small(0b00110u, 5);
  CHECK(r.single);
  CHECK(r.enter == 2);
  CHECK(r.leave == 0);
  CHECK(r.run == 3);
}

TEST_CASE("overlap: the AVX2 path is bitwise the scalar path", "[geometry][overlap][simd]") {
  // On processors with AVX2, pairs of at most 8 vertices each go through the scalar clipper with
  // its prologue (b into a's frame, a's facing and reaching lines) in vector registers. Every field
  // of every result must equal the scalar path's bit for bit: realistic pairs of three samples in
  // all five placements, each with a and b in both orders.
  if (!overlap_detail::avx2_enabled()) {
    WARN("this processor has no AVX2 (or RATCHET_SIMD=off): the AVX2 path is not tested here");
    return;
  }
  long compared = 0, kinds[6] = {};
  for_each_varied_pair(
      {4, 5, 6}, 5, 12,
      [&](const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
          const std::string& what) {
        both_orders(
            a, pa, b, pb,
            [&](const ConvexPolygon& p, const Pose& pp, const ConvexPolygon& q, const Pose& pq, int swap) {
              Overlap o;
              trapped([&] {
                overlap_detail::overlap_avx2(p, pp, q, pq, o);
                return o;
              });
              const Overlap s = overlap_scalar(p, pp, q, pq);
              INFO(what << " swap " << swap << ": kind " << to_string(o.kind) << " / " << to_string(s.kind)
                        << ", area " << o.area << " / " << s.area);
              REQUIRE(bitwise_same(o, s));
              ++kinds[static_cast<int>(s.kind)];
              ++compared;
            });
      });
  INFO(compared << " results compared");
  CHECK(compared >= 20000);
  // The placements reach the other kinds, not only plain contacts.
  CHECK(kinds[static_cast<int>(OverlapKind::kSeparate)] > 0);
  CHECK(kinds[static_cast<int>(OverlapKind::kMultiCrossing)] +
            kinds[static_cast<int>(OverlapKind::kContainment)] >
        0);
}

TEST_CASE("overlap_two: two pairs a call are bitwise two overlap() calls, whichever paths they take",
          "[geometry][overlap][simd]") {
  // overlap_two interleaves the stages of two pairs (on the AVX2 path); each pair may leave the
  // common path at any stage (apart, a facing clip that keeps more of b, a clip to 5 vertices, more
  // than 8 vertices, the scalar code) while the other goes on. Every varied pair of two samples,
  // in both orders, is taken together with the one before it, in both positions: each result must
  // be overlap()'s for that pair, bit for bit.
  struct Case {
    ConvexPolygon a, b;
    Pose pa, pb;
    std::string what;
  };
  std::vector<Case> prev;  // at most one: the case before
  long compared = 0, differ = 0, wide = 0;
  for_each_varied_pair(
      {4, 5}, 5, 21,
      [&](const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
          const std::string& what) {
        both_orders(
            a, pa, b, pb,
            [&](const ConvexPolygon& p, const Pose& pp, const ConvexPolygon& q, const Pose& pq, int swap) {
              const Overlap one = overlap(p, pp, q, pq);
              if (!prev.empty()) {
                const Case& c = prev.front();
                const Overlap before = overlap(c.a, c.pa, c.b, c.pb);
                INFO(c.what << " with " << what << " swap " << swap);
                const auto two = trapped([&] { return overlap_two(c.a, c.pa, c.b, c.pb, p, pp, q, pq); });
                REQUIRE(bitwise_same(two[0], before));
                REQUIRE(bitwise_same(two[1], one));
                const auto back = trapped([&] { return overlap_two(p, pp, q, pq, c.a, c.pa, c.b, c.pb); });
                REQUIRE(bitwise_same(back[0], one));
                REQUIRE(bitwise_same(back[1], before));
                compared += 2;
                differ += before.kind != one.kind ? 1 : 0;
                wide += std::max({c.a.size(), c.b.size(), p.size(), q.size()}) > 8 ? 1 : 0;
              }
              prev.clear();
              prev.push_back(Case{p, q, pp, pq, what + " swap " + std::to_string(swap)});
            });
      });
  INFO(compared << " pairs of pairs compared, " << differ << " with two kinds, " << wide
                << " with a polygon of more than 8 vertices");
  CHECK(compared >= 10000);
  CHECK(differ > compared / 100);  // pairs on different paths, not only two plain contacts
  CHECK(wide > 0);
}

TEST_CASE(
    "overlap: pairs with a polygon of 9-16 vertices take the four-register path, bitwise the scalar one",
    "[geometry][overlap][simd]") {
  // A pair with more than 8 vertices in a polygon (and at most 16 in each) has its prologue on four
  // registers a coordinate (overlap_avx2_wide), then the same clips. When it takes a pair, every
  // field must equal the scalar path's bit for bit; and it must take most of them, or the path is
  // not being tested. The samples' cells of 9 and 10 vertices in all five placements, then
  // near-regular polygons of 9 to 16 vertices against each other and against a pentagon.
  if (!overlap_detail::avx2_enabled()) {
    WARN("this processor has no AVX2 (or RATCHET_SIMD=off): the AVX2 path is not tested here");
    return;
  }
  long compared = 0, taken = 0;
  auto check = [&](const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                   const std::string& what) {
    both_orders(
        a, pa, b, pb,
        [&](const ConvexPolygon& p, const Pose& pp, const ConvexPolygon& q, const Pose& pq, int swap) {
          const Overlap s = overlap_scalar(p, pp, q, pq);
          Overlap o;
          const bool took = trapped([&] { return overlap_detail::overlap_avx2_wide(p, pp, q, pq, o); });
          INFO(what << " swap " << swap << ": kind " << to_string(o.kind) << " / " << to_string(s.kind)
                    << ", area " << o.area << " / " << s.area);
          if (took) REQUIRE(bitwise_same(o, s));
          REQUIRE(bitwise_same(trapped([&] { return overlap(p, pp, q, pq); }), s));
          ++compared;
          taken += took ? 1 : 0;
        });
  };
  for_each_varied_pair({4, 5, 6}, 5, 13,
                       [&](const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                           const std::string& what) {
                         if (std::max(a.size(), b.size()) > 8) check(a, pa, b, pb, what);
                       });
  INFO(compared << " sample pairs compared, " << taken << " taken");
  CHECK(compared >= 500);
  CHECK(taken > compared / 2);

  // Near-regular n-gons: vertex k at angle 2πk/n + up to ±0.2 of the step, radius 0.6 ± 1 %.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto ngon = [&](int n) {
    std::vector<Vec2> v;
    for (int k = 0; k < n; ++k) {
      const double t = 2.0 * std::acos(-1.0) * (k + 0.2 * u(rng)) / n, r = 0.6 * (1.0 + 0.01 * u(rng));
      v.emplace_back(r * std::cos(t), r * std::sin(t));
    }
    return make(v);
  };
  const ConvexPolygon pentagon = ngon(5);
  long synthetic = 0, synthetic_taken = 0, four_registers = 0;  // the last: all four registers in use
  for (int n = 9; n <= 16; ++n) {
    const ConvexPolygon a = ngon(n), b = ngon(n == 16 ? 9 : n + 1);
    for (const ConvexPolygon* other : {&b, &pentagon}) {
      const double reach = a.bounding_radius() + other->bounding_radius();
      for (int dir = 0; dir < 12; ++dir) {
        for (double fraction : {0.9, 0.95, 0.99}) {
          const double phi = 2.0 * std::acos(-1.0) * (dir + 0.5 * u(rng)) / 12.0;
          const Pose pa{Vec2(0.3 * u(rng), 0.3 * u(rng)), Rot::from_angle(u(rng))};
          const Pose pb{pa.r + fraction * reach * Vec2(std::cos(phi), std::sin(phi)),
                        Rot::from_angle(3.0 * u(rng))};
          const long before = taken;
          check(a, pa, *other, pb, std::to_string(n) + "-gon dir " + std::to_string(dir));
          synthetic += 2, synthetic_taken += taken - before;
          if (n >= 13) four_registers += taken - before;
        }
      }
    }
  }
  // Some of these placements leave b apart or clip more than 2 of its vertices off by the facing
  // line; the scalar code decides those.
  INFO(synthetic << " synthetic pairs compared, " << synthetic_taken << " taken, " << four_registers
                 << " of 13-16 vertices");
  CHECK(synthetic == 8 * 2 * 12 * 3 * 2);
  CHECK(synthetic_taken > synthetic / 3);
  CHECK(four_registers > synthetic / 8);
}

TEST_CASE(
    "overlap: a facing clip that keeps 3-6 vertices of b goes on in two registers, bitwise the scalar one",
    "[geometry][overlap][simd]") {
  // A hexagon or octagon b pushed a third to two thirds of its width into a square a through its
  // right edge, at many turns: the facing line keeps 3 to 6 of b's vertices, 5 to 8 after the clip,
  // which the AVX2 path clips on in two registers a coordinate (overlap_avx2_wide; overlap() gets
  // there when the one-register prologue turns the pair down). Bitwise the scalar path, and taken.
  if (!overlap_detail::avx2_enabled()) {
    WARN("this processor has no AVX2 (or RATCHET_SIMD=off): the AVX2 path is not tested here");
    return;
  }
  const ConvexPolygon a = box(2.0, 2.0);
  const Pose pa{Vec2(0.0, 0.0), Rot::from_angle(0.0)};
  long compared = 0, taken = 0;
  for (int n : {6, 8}) {
    std::vector<Vec2> v;
    for (int k = 0; k < n; ++k) {
      const double t = 2.0 * std::acos(-1.0) * k / n;
      v.emplace_back(0.5 * std::cos(t), 0.5 * std::sin(t));
    }
    const ConvexPolygon b = make(v);
    for (double inside : {0.35, 0.5, 0.65}) {
      for (int turn = 0; turn < 24; ++turn) {
        const Pose pb{Vec2(1.5 - inside, 0.1 * std::sin(turn)), Rot::from_angle(0.13 * turn)};
        const Overlap s = overlap_scalar(a, pa, b, pb);
        Overlap o;
        const bool took = trapped([&] { return overlap_detail::overlap_avx2_wide(a, pa, b, pb, o); });
        INFO(n << "-gon, " << inside << " inside, turn " << turn << ": kind " << to_string(s.kind));
        if (took) REQUIRE(bitwise_same(o, s));
        REQUIRE(bitwise_same(trapped([&] { return overlap(a, pa, b, pb); }), s));
        ++compared;
        taken += took ? 1 : 0;
      }
    }
  }
  INFO(compared << " compared, " << taken << " taken");
  CHECK(compared == 2 * 3 * 24);
  CHECK(taken > compared * 9 / 10);
}

TEST_CASE("overlap: a vertex within rounding of a later line is left to the scalar box test",
          "[geometry][overlap][simd]") {
  // After the facing line has cut, the scalar code skips a line when the box of what is left lies
  // inside it, even if a vertex is outside by a rounding error; the vector paths clip instead
  // where a vertex is outside by more than that, and must hand such a line back. Here b pokes
  // into a's top edge next to its right corner, with two vertices at x = 1 + k ulp, on or beside
  // the line of a's right edge: the first clip leaves a quad whose right side is within rounding
  // of that line. Every result must be the scalar path's bit for bit.
  const ConvexPolygon a = box(2.0, 2.0);
  const Pose pa{Vec2(0.0, 0.0), Rot::from_angle(0.0)};
  long compared = 0;
  for (double depth : {0.01, 0.003, 1e-4}) {
    for (double left : {0.5, 0.9, 0.99}) {
      for (int k = -6; k <= 6; ++k) {
        const double edge = 1.0 + k * std::numeric_limits<double>::epsilon();
        const std::vector<Vec2> world = {{left, 1.0 - depth}, {edge, 1.0 - depth}, {edge, 1.2}, {left, 1.2}};
        Vec2 c;
        auto made = ConvexPolygon::from_vertices(world, &c);
        REQUIRE(made.ok());
        const ConvexPolygon b = std::move(made).value();
        for (double turn : {0.0, 1e-15, -1e-15}) {
          const Pose pb{c, Rot::from_angle(turn)};
          for (int swap = 0; swap < 2; ++swap) {
            const Overlap o = trapped([&] { return swap ? overlap(b, pb, a, pa) : overlap(a, pa, b, pb); });
            const Overlap s = swap ? overlap_scalar(b, pb, a, pa) : overlap_scalar(a, pa, b, pb);
            INFO("depth " << depth << " left " << left << " k " << k << " turn " << turn << " swap " << swap
                          << ": kind " << to_string(o.kind) << " / " << to_string(s.kind));
            REQUIRE(bitwise_same(o, s));
            ++compared;
          }
        }
      }
    }
  }
  CHECK(compared == 3 * 3 * 13 * 3 * 2);
}

TEST_CASE("overlap: two bars crossing, a four-vertex overlap with two chains", "[geometry][overlap][simd]") {
  // A thin tapered bar b across a bar a: the overlap is a quadrilateral whose edges are a's, b's,
  // a's and b's in turn, so four crossings in two chains. It stays within the vector paths' four
  // lanes through both clips, and their one-chain test must turn it down (a test that accepted
  // four owner changes as one chain would report a contact with two crossings). Against the exact
  // kernel and bitwise against the scalar path, in both orders.
  const ConvexPolygon a = box(4.0, 0.4);
  const Pose pa{Vec2(0.0, 0.0), Rot::from_angle(0.0)};
  Vec2 c;
  const std::vector<Vec2> bar = {{-0.25, -2.0}, {0.25, -2.0}, {0.15, 2.0}, {-0.15, 2.0}};
  auto made = ConvexPolygon::from_vertices(bar, &c);
  REQUIRE(made.ok());
  const ConvexPolygon b = std::move(made).value();
  int cases = 0;
  for (double turn : {0.0, 0.3, -0.7, 1.2, 2.5}) {
    for (const Vec2& shift : {Vec2(0.0, 0.0), Vec2(0.3, 0.05), Vec2(-0.6, -0.08)}) {
      const Pose pb{shift, Rot::from_angle(turn)};
      check_case("turn " + std::to_string(turn) + " shift " + std::to_string(shift.x()), a, pa, b, pb,
                 {{K::kMultiCrossing}});
      CHECK(overlap(a, pa, b, pb).crossings == 4);
      ++cases;
    }
  }
  CHECK(cases == 15);
}

TEST_CASE("overlap: the AVX-512 path is bitwise the scalar path, and takes the common pairs",
          "[geometry][overlap][simd]") {
  // overlap() takes a vectorised path on processors with AVX-512 and falls back to the scalar code
  // for every case off its common path. Results must not depend on the machine: every field of
  // every result here must equal the scalar path's bit for bit, on realistic pairs, on pairs
  // pushed 0–30 % deeper and turned by up to ±0.5 rad (containment, many crossings), and on pairs
  // that are merely near (separate, touching). And the path must take at least 90 % of the
  // realistic pairs, or it would be dead weight.
  if (std::string(overlap_path()) != "avx512") {
    WARN("this processor has no AVX-512 (or RATCHET_SIMD=off): overlap() is not the AVX-512 path");
    return;
  }
  long compared = 0, realistic = 0, taken = 0;
  for_each_varied_pair({1, 2, 3}, 4, 11,
                       [&](const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                           const std::string& what) {
                         if (what.ends_with("variant 0") && a.size() <= 8 && b.size() <= 8) {
                           ++realistic;
                           Overlap fast;
                           taken += overlap_detail::overlap_avx512(a, pa, b, pb, fast);
                         }
                         const Overlap o = trapped([&] { return overlap(a, pa, b, pb); });
                         const Overlap s = overlap_scalar(a, pa, b, pb);
                         INFO(what << ": kind " << to_string(o.kind) << " / " << to_string(s.kind)
                                   << ", area " << o.area << " / " << s.area);
                         REQUIRE(bitwise_same(o, s));
                         ++compared;
                       });
  INFO(compared << " results compared; the fast path took " << taken << " of " << realistic
                << " realistic pairs");
  CHECK(compared >= 8000);
  CHECK(taken >= 0.9 * realistic);
}
