// libFuzzer target: the clipper against CGAL's exact kernel on arbitrary convex pairs.
// The input bytes pick two convex polygons (points on stretched circles at sorted angles) and
// their poses, placed so that their bounding circles meet. Any NaN, an area off by more than
// 1e-12 s² (s the larger bounding radius), a reliable normal with the wrong crossing count, or a
// result of overlap() that is not bitwise the scalar path's aborts.
// The same bytes then pick a wall through a's bounding circle (from clear of a to beyond it):
// overlap(a, wall) must be bitwise the general clip's (overlap_wall_general), finite, and within
// 1e-12 s² of the exact overlap with the solid (a box of side 40 s, one edge on the wall line).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "geometry/overlap_internal.h"
#include "ratchet/sim/geometry/overlap.h"
#include "support/exact_overlap.h"
#include "support/same_overlap.h"

using namespace ratchet;

namespace {

struct Bytes {
  const std::uint8_t* p;
  std::size_t n;
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      v = (v << 8) | (n ? *p : 0);
      if (n) ++p, --n;
    }
    return v;
  }
  double unit() { return u32() / 4294967296.0; }  // [0, 1)
};

bool make_polygon(Bytes& in, ConvexPolygon* out) {
  const int n = 3 + static_cast<int>(in.u32() % 10);
  std::vector<double> angles;
  for (int k = 0; k < n; ++k) angles.push_back(2.0 * M_PI * in.unit());
  std::sort(angles.begin(), angles.end());
  const double rx = 0.05 + 2.0 * in.unit(), ry = 0.05 + 2.0 * in.unit();
  std::vector<Vec2> v;
  for (double t : angles) v.emplace_back(rx * std::cos(t), ry * std::sin(t));
  auto p = ConvexPolygon::from_vertices(v);
  if (!p) return false;
  *out = std::move(p).value();
  return true;
}

void print(const char* name, const ConvexPolygon& p, const Pose& q) {
  std::fprintf(stderr, "%s: pose (%.17g, %.17g) c %.17g s %.17g; vertices", name, q.r.x(), q.r.y(), q.q.c,
               q.q.s);
  for (const Vec2& v : p.vertices()) std::fprintf(stderr, " (%.17g, %.17g)", v.x(), v.y());
  std::fprintf(stderr, "\n");
}

void fail(const char* what, const Overlap& o, const testing::ExactOverlap& ex, const ConvexPolygon& a,
          const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  std::fprintf(stderr, "%s: kind %s area %.17g exact %.17g crossings %d exact %d\n", what, to_string(o.kind),
               o.area, ex.area, o.crossings, ex.crossings);
  print("a", a, pa);
  print("b", b, pb);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in{data, size};
  ConvexPolygon a = ConvexPolygon::from_vertices(std::vector<Vec2>{{0, 0}, {1, 0}, {0, 1}}).value(), b = a;
  if (!make_polygon(in, &a) || !make_polygon(in, &b)) return 0;
  const double far = (in.u32() % 4 == 0) ? 1e6 : 0.0;  // sometimes far from the origin
  const Vec2 ra(far + 4.0 * (in.unit() - 0.5), -far + 4.0 * (in.unit() - 0.5));
  const double reach = a.bounding_radius() + b.bounding_radius();
  const double dist = reach * in.unit(), dir = 2.0 * M_PI * in.unit();
  const Pose pa = Pose::from(ra, 2.0 * M_PI * in.unit());
  const Pose pb = Pose::from(ra + dist * Vec2(std::cos(dir), std::sin(dir)), 2.0 * M_PI * in.unit());

  const Overlap o = overlap(a, pa, b, pb);
  const auto ex = testing::exact_overlap(a, pa, b, pb);
  // Each check aborts with the failing pair printed; libFuzzer keeps the input as a crash file.
#define FUZZ_CHECK(cond, what) \
  if (!(cond)) fail(what, o, ex, a, pa, b, pb)
  FUZZ_CHECK(std::isfinite(o.area) && o.centroid.allFinite() && o.normal.allFinite(), "non-finite");
  const double s = std::max(a.bounding_radius(), b.bounding_radius());
  FUZZ_CHECK(std::abs(o.area - ex.area) <= 1e-12 * s * s, "area");
  FUZZ_CHECK(!o.normal_is_reliable() || ex.shared_boundary || o.crossings == ex.crossings, "crossings");
  // The AVX-512 path (where the processor has it) against the scalar path: bit for bit.
  FUZZ_CHECK(testing::bitwise_same(o, overlap_scalar(a, pa, b, pb)), "the vector and scalar paths differ");
#undef FUZZ_CHECK

  // A wall: the solid {n·x ≤ offset}, its line at signed distance h0 from a's centroid, in
  // ±1.2 bounding radii. (Past the end of the input the bytes read as zeros: shifted so that zeros
  // give a wall at a slant that cuts a.)
  const double u_phi = in.unit(), u_h = in.unit();
  const double phi = 2.0 * M_PI * std::fmod(u_phi + 0.1, 1.0);
  const double h0 = (1.2 - 2.4 * std::fmod(u_h + 0.6, 1.0)) * a.bounding_radius();
  const Vec2 n(std::cos(phi), std::sin(phi));
  // a near the origin: far from it, the wall's offset alone rounds by more than the tolerance
  // (1e6 · 2⁻⁵³ ≈ 1e-10), and there is no exact solid to compare with.
  const Pose pw{ra - Vec2(far, -far), pa.q};
  const HalfPlane wall{n, n.dot(pw.r) + h0};
  const Overlap w = overlap(a, pw, wall);
  const double side = 40.0 * s;
  const ConvexPolygon solid = ConvexPolygon::from_vertices(std::vector<Vec2>{{-0.5 * side, -0.5 * side},
                                                                             {0.5 * side, -0.5 * side},
                                                                             {0.5 * side, 0.5 * side},
                                                                             {-0.5 * side, 0.5 * side}})
                                  .value();
  // Body +y along n: the box's top edge on the wall line.
  const Pose ps{pw.r + (h0 - 0.5 * side) * n, Rot{n.y(), -n.x()}};
  const auto ew = testing::exact_overlap(a, pw, solid, ps);
#define WALL_CHECK(cond, what) \
  if (!(cond)) fail(what, w, ew, a, pw, solid, ps)
  WALL_CHECK(std::isfinite(w.area) && w.centroid.allFinite() && w.normal.allFinite(), "wall: non-finite");
  WALL_CHECK(std::abs(w.area - ew.area) <= 1e-12 * s * s, "wall: area");
  WALL_CHECK(testing::bitwise_same(w, overlap_detail::overlap_wall_general(a, pw, wall)),
             "wall: the common-case path and the general clip differ");
#undef WALL_CHECK
  return 0;
}
