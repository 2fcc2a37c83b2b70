// The only CGAL translation unit of the tests.
#include "support/exact_overlap.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <iterator>
#include <list>
#include <stdexcept>
#include <string>
#include <vector>

// An invariant of the reference itself: if it fails, the reference is wrong, not the code under test.
#define REFERENCE_CHECK(cond, what)                                                 \
  do {                                                                              \
    if (!(cond)) throw std::logic_error(std::string("exact reference: ") + (what)); \
  } while (0)

namespace ratchet::testing {

namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using FT = K::FT;
using Point = K::Point_2;
using Segment = K::Segment_2;
using Polygon = CGAL::Polygon_2<K>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<K>;

double to_d(const FT& x) {
  return CGAL::to_double(CGAL::exact(x));
}

Polygon place(const ConvexPolygon& p, const Pose& pose) {
  Polygon out;
  const FT c(pose.q.c), s(pose.q.s), rx(pose.r.x()), ry(pose.r.y());
  for (const Vec2& v : p.vertices()) {
    const FT vx(v.x()), vy(v.y());
    out.push_back(Point(rx + c * vx - s * vy, ry + s * vx + c * vy));
  }
  return out;
}

bool on_boundary(const Polygon& p, const Point& q) {
  for (auto e = p.edges_begin(); e != p.edges_end(); ++e)
    if (e->has_on(q)) return true;
  return false;
}

}  // namespace

ExactOverlap exact_overlap(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  ExactOverlap out;
  const Polygon A = place(a, pa), B = place(b, pb);
  std::list<PolygonWithHoles> parts;
  REFERENCE_CHECK(A.is_convex() && A.is_counterclockwise_oriented(), "first polygon not convex and CCW");
  REFERENCE_CHECK(B.is_convex() && B.is_counterclockwise_oriented(), "second polygon not convex and CCW");
  CGAL::intersection(A, B, std::back_inserter(parts));
  // Two convex polygons meet in at most one convex piece without holes.
  REFERENCE_CHECK(parts.size() <= 1, "intersection of convex polygons in several pieces");
  for (const auto& part : parts) REFERENCE_CHECK(!part.has_holes(), "intersection with a hole");
  FT area2(0), cx(0), cy(0);
  const FT ox(pa.r.x()), oy(pa.r.y());
  std::vector<Point> ring;
  for (const auto& part : parts) {
    const Polygon& o = part.outer_boundary();
    for (std::size_t i = 0; i < o.size(); ++i) {
      const Point& p = o[i];
      const Point& q = o[(i + 1) % o.size()];
      const FT w = (p.x() - ox) * (q.y() - oy) - (q.x() - ox) * (p.y() - oy);
      area2 += w;
      cx += w * ((p.x() - ox) + (q.x() - ox));
      cy += w * ((p.y() - oy) + (q.y() - oy));
    }
    if (ring.empty()) ring.assign(o.vertices_begin(), o.vertices_end());
  }
  if (area2 == 0) return out;
  out.empty = false;
  out.area = to_d(area2 / 2);
  out.centroid = Vec2(to_d(cx / (3 * area2)), to_d(cy / (3 * area2)));

  // Owner of each edge of the overlap: on a's boundary, on b's, or on both.
  const std::size_t n = ring.size();
  std::vector<int> owner;  // 1 = a, 2 = b, 3 = both
  for (std::size_t i = 0; i < n; ++i) {
    const Point& p = ring[i];
    const Point& q = ring[(i + 1) % n];
    const Point mid = CGAL::midpoint(p, q);
    const int own = (on_boundary(A, mid) ? 1 : 0) | (on_boundary(B, mid) ? 2 : 0);
    if (own == 3) out.shared_boundary = true;
    owner.push_back(own);
  }
  int switches = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int x = owner[i], y = owner[(i + 1) % n];
    if ((x == 1 && y == 2) || (x == 2 && y == 1)) ++switches;
  }
  out.crossings = switches;
  return out;
}

}  // namespace ratchet::testing
