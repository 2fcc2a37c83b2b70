// Small 2D math on top of Eigen's fixed-size types: the cross product, perpendiculars and a
// rotation stored as (cos, sin) so that hot loops never call trigonometric functions.
#pragma once

#include <Eigen/Core>
#include <bit>
#include <cmath>
#include <cstdint>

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

/// cos θ and sin θ together, in the project's own arithmetic: every grain's pose comes from here,
/// once per grain and step, and its bits do not depend on which libm a machine has. (With the C
/// library's sincos that call was 3.7 % of bench step's perf samples; in bench step's phase times
/// the change was within the machine's noise.)
///
/// Method: θ = k π/2 + r with k the nearest integer to θ·2/π and r = θ − k π/2 from π/2 in three
/// parts (the first two of 33 bits, so that k times them is exact for |k| < 2²⁰), |r| ≲ π/4; then
/// the Taylor series of sin r to r¹⁷ and of cos r to r¹⁸ (their first omitted terms are below
/// 1e-19 on |r| ≤ π/4), and the quadrant k mod 4 swaps and negates. Error (tested against long
/// double): within 1.5 ulp for |θ| ≤ 4 and 2.5 ulp up to 8e5, and within 2⁻⁶⁰ absolute where a
/// value passes through zero. Beyond |θ| = 8e5 (and for NaN and ±∞) it returns std::cos and
/// std::sin.
struct CosSin {
  double c, s;
};
/// The libm fallback (|θ| > 8e5, NaN, ±∞), out of line and cold: no grain's angle takes it in
/// practice, and the common path below keeps its registers.
[[gnu::noinline, gnu::cold]] inline CosSin cos_sin_libm(double theta) {
  return {std::cos(theta), std::sin(theta)};
}
inline CosSin cos_sin(double theta) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kP1 = 0x1.921fb544p0;  // π/2 = kP1 + kP2 + kP3 (+ O(2⁻¹²⁰))
  constexpr double kP2 = 0x1.0b4611a6p-34;
  constexpr double kP3 = 0x1.3198a2e037073p-69;
  constexpr double kShift = 0x1.8p52;  // adding it rounds to an integer, held in the low bits
  if (!(std::abs(theta) <= 8e5)) [[unlikely]]
    return cos_sin_libm(theta);
  const double t = theta * kTwoOverPi + kShift;
  const double k = t - kShift;
  const auto quadrant = static_cast<unsigned>(std::bit_cast<std::uint64_t>(t) & 3u);
  const double r = ((theta - k * kP1) - k * kP2) - k * kP3;
  const double z = r * r;
  // sin r = r + r³ ps(z), cos r = 1 − z/2 + z² pc(z) with z = r²; the polynomials in Estrin's
  // form (pairs, then pairs of pairs: a third of Horner's chain of dependent steps).
  const double z2 = z * z, z4 = z2 * z2;
  const double ps = ((-1.0 / 6.0 + z * (1.0 / 120.0)) + z2 * (-1.0 / 5040.0 + z * (1.0 / 362880.0))) +
                    z4 * ((-1.0 / 39916800.0 + z * (1.0 / 6227020800.0)) +
                          z2 * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)));
  const double pc = ((1.0 / 24.0 + z * (-1.0 / 720.0)) + z2 * (1.0 / 40320.0 + z * (-1.0 / 3628800.0))) +
                    z4 * ((1.0 / 479001600.0 + z * (-1.0 / 87178291200.0)) +
                          z2 * (1.0 / 20922789888000.0 + z * (-1.0 / 6402373705728000.0)));
  const double sr = r + (z * r) * ps;
  // 1 − z/2 with its rounding error carried into the small terms.
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double cr = w + (((1.0 - w) - hz) + z2 * pc);
  // The quadrant by bit operations (no branch to mispredict): swap when k is odd, then negate cos
  // for k mod 4 = 1, 2 and sin for k mod 4 = 2, 3.
  const std::uint64_t bs = std::bit_cast<std::uint64_t>(sr), bc = std::bit_cast<std::uint64_t>(cr);
  const std::uint64_t swap = std::uint64_t(0) - (quadrant & 1u);
  const std::uint64_t c = (bs & swap) | (bc & ~swap), s = (bc & swap) | (bs & ~swap);
  return {std::bit_cast<double>(c ^ (std::uint64_t((quadrant + 1u) & 2u) << 62)),
          std::bit_cast<double>(s ^ (std::uint64_t(quadrant & 2u) << 62))};
}

/// A rotation by an angle, stored as its cosine and sine.
struct Rot {
  double c = 1.0;  ///< cos θ
  double s = 0.0;  ///< sin θ

  static Rot from_angle(double theta) {
    const CosSin cs = cos_sin(theta);
    return {cs.c, cs.s};
  }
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
