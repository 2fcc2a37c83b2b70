#include "ratchet/sim/geometry/polygon.h"

#include <cmath>
#include <numbers>
#include <string>

namespace ratchet {

namespace {
// Counted from 0, as the scene file's vertex list and the CSVs count them; said, since a user
// counting from 1 would look at the wrong one.
std::string vtx(int k) {
  return "vertex " + std::to_string(k) + " (from 0)";
}
}  // namespace

double ConvexPolygon::equivalent_radius() const {
  return std::sqrt(area_ / std::numbers::pi);
}

Result<ConvexPolygon> ConvexPolygon::from_vertices(std::span<const Vec2> in, Vec2* centroid_out) {
  using R = Result<ConvexPolygon>;
  const int n = static_cast<int>(in.size());
  if (n < 3) return R::failure("a polygon needs at least 3 vertices, got " + std::to_string(n));
  if (n > kMaxVertices)
    return R::failure("a polygon has at most " + std::to_string(kMaxVertices) + " vertices, got " +
                      std::to_string(n));
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(in[k].x()) || !std::isfinite(in[k].y()))
      return R::failure(vtx(k) + " has a non-finite coordinate");

  // Area and centroid from a fan around vertex 0: coordinates relative to a vertex keep the
  // products small when the polygon sits far from the origin.
  const Vec2 o = in[0];
  double a2 = 0.0;
  Vec2 c = Vec2::Zero();
  for (int k = 1; k + 1 < n; ++k) {
    const Vec2 p = in[k] - o, q = in[k + 1] - o;
    const double w = cross(p, q);
    a2 += w;
    c += w * (p + q);
  }
  double extent = 0.0;
  for (int k = 0; k < n; ++k) extent = std::max(extent, (in[k] - o).norm());
  if (!(extent > 0.0)) return R::failure("all vertices coincide");
  // The moment of inertia grows as the size to the fourth: past about 1e75 it is no number.
  if (!(extent <= 1e75) || !std::isfinite(a2) || !std::isfinite(c.x()) || !std::isfinite(c.y()))
    return R::failure("the polygon is too large for its area and moment of inertia to be numbers");
  if (a2 <= 0.0) {
    // Tell a clockwise convex polygon apart from a merely degenerate or tangled one.
    if (a2 < 0.0) {
      bool all_right = true;
      for (int k = 0; k < n && all_right; ++k) {
        const Vec2 e0 = in[k] - in[(k + n - 1) % n], e1 = in[(k + 1) % n] - in[k];
        all_right = cross(e0, e1) < 0.0;
      }
      if (all_right) return R::failure("vertices are clockwise; give them counter-clockwise");
    }
    return R::failure("the polygon has no positive area (non-convex or degenerate)");
  }
  const Vec2 centroid = o + c / (3.0 * a2);

  ConvexPolygon poly;
  poly.vertices_.resize(n);
  for (int k = 0; k < n; ++k) poly.vertices_[k] = in[k] - centroid;
  double radius = 0.0;
  for (const Vec2& v : poly.vertices_) radius = std::max(radius, v.norm());

  // Repeated, collinear and reflex vertices; total turning must be exactly one revolution (a
  // pentagram turns left everywhere but twice around).
  for (int k = 0; k < n; ++k)
    if ((poly.vertices_[(k + 1) % n] - poly.vertices_[k]).norm() <= kRepeatTolerance * radius)
      return R::failure(vtx(k) + " and " + vtx((k + 1) % n) + " repeat");
  double turning = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2& prev = poly.vertices_[(k + n - 1) % n];
    const Vec2& cur = poly.vertices_[k];
    const Vec2& next = poly.vertices_[(k + 1) % n];
    const Vec2 e0 = cur - prev, e1 = next - cur;
    const double l0 = e0.norm(), l1 = e1.norm();
    const double s = cross(e0, e1) / (l0 * l1);
    if (std::abs(s) <= kCollinearTolerance && e0.dot(e1) > 0.0)
      return R::failure(vtx(k) + " is collinear with its neighbours");
    if (s < 0.0 || (std::abs(s) <= kCollinearTolerance))
      return R::failure("the polygon is not convex at " + vtx(k));
    turning += std::atan2(cross(e0, e1), e0.dot(e1));
  }
  if (std::abs(turning - 2.0 * std::numbers::pi) > 1e-6)
    return R::failure("the polygon winds more than once (self-intersecting)");

  poly.normals_.resize(n);
  poly.offsets_.resize(n);
  double j = 0.0, a2c = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2& p = poly.vertices_[k];
    const Vec2& q = poly.vertices_[(k + 1) % n];
    const Vec2 nk = perp_cw(q - p).normalized();
    poly.normals_[k] = nk;
    poly.offsets_[k] = nk.dot(p);
    const double w = cross(p, q);
    a2c += w;
    j += w * (p.squaredNorm() + p.dot(q) + q.squaredNorm());
  }
  poly.area_ = 0.5 * a2c;
  poly.polar_moment_ = j / 12.0;
  poly.bounding_radius_ = radius;
  poly.size_ = n;
  if (n <= kLaneCount) {
    for (int k = 0; k < n; ++k)
      poly.lanes_.vx[k] = poly.vertices_[k].x(), poly.lanes_.vy[k] = poly.vertices_[k].y();
    for (int k = 0; k < kLaneCount; ++k) {  // the lines again from lane n on (Lanes)
      poly.lanes_.nx[k] = poly.normals_[k % n].x(), poly.lanes_.ny[k] = poly.normals_[k % n].y();
      poly.lanes_.off[k] = poly.offsets_[k % n];
    }
  }
  if (centroid_out) *centroid_out = centroid;
  return poly;
}

}  // namespace ratchet
