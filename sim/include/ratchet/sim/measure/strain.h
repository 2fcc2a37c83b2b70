// The strain of the central grain set from the displacement gradient (MODEL.md, Measurements).
//
// The grains whose centroids lie within a radius of the sample centre at the start of cycling form
// a fixed set. Their initial centroids are triangulated (Delaunay, CGAL), hull slivers dropped; each
// triangle has one constant displacement gradient from its three centroid displacements, and the
// area-weighted mean over the triangles is H. ε = sym(H), ε1 ≥ ε2 its eigenvalues, γ = ε1 − ε2 and
// the volumetric strain ε_v = ε1 + ε2 (tension positive: compaction is ε_v < 0). For an affine
// motion of the centroids, x' = x0 + F (x − c), H = F − I exactly; for a rigid rotation by θ,
// ε = (cos θ − 1) I = O(θ²).
//
// Sliver rule [choice]: a triangle with an edge on the hull whose radius ratio 2 r_in / R_circ is
// below 0.35 (an equilateral triangle has 1) is dropped, repeatedly, as the hull moves inwards.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "ratchet/sim/core/math.h"
#include "ratchet/sim/core/result.h"

namespace ratchet {

struct StrainReading {
  Mat2 gradient = Mat2::Zero();  ///< H, the mean displacement gradient
  Mat2 strain = Mat2::Zero();    ///< ε = sym(H)
  double e1 = 0.0, e2 = 0.0;     ///< eigenvalues of ε, e1 ≥ e2
  double gamma = 0.0;            ///< e1 − e2
  double volumetric = 0.0;       ///< e1 + e2 = tr ε
  /// Mean rotation of the set: the antisymmetric part of H, (H10 − H01)/2 (unit: rad).
  double rotation = 0.0;
};

class StrainGauge {
 public:
  /// The set: grains with centroid within `radius` of `centre` among `reference` (the positions at
  /// the start of cycling). Fails with one line if fewer than three grains remain or every
  /// triangle is degenerate.
  static Result<StrainGauge> create(std::span<const Vec2> reference, Vec2 centre, double radius);
  /// An explicit set of grain ids (indices into `reference`).
  static Result<StrainGauge> create_from_ids(std::span<const Vec2> reference, std::vector<int> ids);

  const std::vector<int>& ids() const { return ids_; }
  /// Kept triangles, as grain ids.
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  double area() const { return area_; }  ///< total area of the kept triangles (unit: ℓ²)

  /// The reading for the current positions of all grains (indexed like `reference`).
  StrainReading measure(std::span<const Vec2> positions) const;

 private:
  std::vector<int> ids_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<Mat2> inverse_;    ///< per triangle: [X1 − X0, X2 − X0]⁻¹
  std::vector<double> weight_;   ///< per triangle: area / total area
  std::vector<Vec2> reference_;  ///< the reference positions of all grains
  double area_ = 0.0;
};

/// Eigen-decomposition of a symmetric strain into the reading's scalar fields.
StrainReading strain_reading(const Mat2& gradient);

}  // namespace ratchet
