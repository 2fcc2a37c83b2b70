// Small 2D math on top of Eigen's fixed-size types: the cross product, perpendiculars and a
// rotation stored as (cos, sin) so that hot loops never call trigonometric functions.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace ratchet {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

/// z-component of the 3D cross product of two in-plane vectors.
inline double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
/// a rotated by +90° (ẑ × a).
inline Vec2 perp(const Vec2& a) {
  return Vec2(-a.y(), a.x());
}
/// a rotated by −90° (R₋₉₀ a = −ẑ × a).
inline Vec2 perp_cw(const Vec2& a) {
  return Vec2(a.y(), -a.x());
}

/// A rotation by an angle, stored as its cosine and sine.
struct Rot {
  double c = 1.0;  ///< cos θ
  double s = 0.0;  ///< sin θ

  static Rot from_angle(double theta) { return {std::cos(theta), std::sin(theta)}; }
  Vec2 apply(const Vec2& v) const { return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y()); }
  /// The inverse rotation (the transpose).
  Vec2 apply_inv(const Vec2& v) const { return Vec2(c * v.x() + s * v.y(), -s * v.x() + c * v.y()); }
  /// this⁻¹ ∘ other: the rotation of `other` seen from this frame.
  Rot relative(const Rot& other) const { return {c * other.c + s * other.s, c * other.s - s * other.c}; }
};

/// Where a rigid body is: its centroid position (units of ℓ) and orientation.
struct Pose {
  Vec2 r = Vec2::Zero();  ///< centroid position (unit: ℓ)
  Rot q;                  ///< orientation

  static Pose from(const Vec2& r, double theta) { return {r, Rot::from_angle(theta)}; }
  Vec2 to_world(const Vec2& body) const { return r + q.apply(body); }
  Vec2 to_body(const Vec2& world) const { return q.apply_inv(world - r); }
};

}  // namespace ratchet
