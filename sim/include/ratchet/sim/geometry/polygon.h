// ConvexPolygon: the shape of one grain, in its body frame.
#pragma once

#include <span>
#include <vector>

#include "ratchet/sim/core/math.h"
#include "ratchet/sim/core/result.h"

namespace ratchet {

/// A convex polygon in its body frame: vertices counter-clockwise, centroid at the origin.
/// Per edge k (from vertex k to k+1) it keeps the outward unit normal and the line offset, so that
/// clipping against it needs no square roots. Units: lengths in ℓ, areas in ℓ².
class ConvexPolygon {
 public:
  /// More vertices than any grain of this tool needs; the overlap routines size their scratch
  /// buffers from it.
  static constexpr int kMaxVertices = 64;
  /// Two consecutive vertices closer than this (relative to the polygon's radius) are "repeated".
  static constexpr double kRepeatTolerance = 1e-13;
  /// A turn whose |sin| is below this is "collinear" (179.9999° interior angles are accepted).
  static constexpr double kCollinearTolerance = 1e-12;

  /// Builds a polygon from vertices in any frame, counter-clockwise. On success the polygon is
  /// centred on its centroid; `centroid_out`, if given, receives that centroid in the input frame.
  /// Fails (with a message naming the vertex) on: fewer than 3 or more than kMaxVertices vertices,
  /// non-finite coordinates, repeated or collinear vertices, clockwise order, non-convexity.
  static Result<ConvexPolygon> from_vertices(std::span<const Vec2> vertices, Vec2* centroid_out = nullptr);

  /// The empty polygon (no vertices): a placeholder that every consumer rejects (size() < 3).
  ConvexPolygon() = default;

  int size() const { return size_; }
  const std::vector<Vec2>& vertices() const { return vertices_; }
  const Vec2& vertex(int k) const { return vertices_[k]; }
  /// Outward unit normal of edge k (vertex k → vertex k+1).
  const Vec2& normal(int k) const { return normals_[k]; }
  const std::vector<Vec2>& normals() const { return normals_; }
  const std::vector<double>& offsets() const { return offsets_; }
  /// n_k · v_k: the edge line is {x : n_k·x = offset(k)}, the interior n_k·x < offset(k).
  double offset(int k) const { return offsets_[k]; }

  double area() const { return area_; }  ///< (unit: ℓ²)
  /// ∫ |x|² dA about the centroid (unit: ℓ⁴); the moment of inertia is density × this.
  double polar_moment() const { return polar_moment_; }
  double inertia(double density) const { return density * polar_moment_; }
  /// max |v_k|: the radius of the smallest origin-centred circle holding the polygon (unit: ℓ).
  double bounding_radius() const { return bounding_radius_; }
  /// sqrt(area/π): the radius of the disc of equal area, used in the characteristic length.
  double equivalent_radius() const;

  /// Polygons of at most this many vertices also keep their vertices, normals and offsets in lanes.
  static constexpr int kLaneCount = 16;
  /// The vertices, normals and offsets deinterleaved (x of vertex k at vx[k], …): what the vector
  /// overlap paths load as whole registers, where a load from the interleaved arrays needed masks
  /// and shuffles. Vertex lanes from size() on are 0; edge lane k ≥ size() holds edge k mod size(),
  /// so that line f + j (f, j < size() ≤ 8) is at lane f + j without a wrap-around, and the
  /// lanes of a register beyond size() repeat lines before them (a maximum over the register, and
  /// its first lane, are the valid lanes'). All 0 for a polygon of more than kLaneCount.
  struct Lanes {
    alignas(32) double vx[kLaneCount], vy[kLaneCount];
    alignas(32) double nx[kLaneCount], ny[kLaneCount], off[kLaneCount];
  };
  const Lanes& lanes() const { return lanes_; }

 private:
  std::vector<Vec2> vertices_;
  std::vector<Vec2> normals_;
  std::vector<double> offsets_;
  double area_ = 0.0;
  double polar_moment_ = 0.0;
  double bounding_radius_ = 0.0;
  int size_ = 0;  // vertices_.size(), kept apart: read by every overlap query
  Lanes lanes_{};
};

/// The characteristic length of a contact, L_c = 4 R_i R_j / (R_i + R_j), with R the equivalent
/// radius of each grain (MODEL.md, [choice] from the authors' later papers). The only definition in
/// the code: the wall form below is its limit R_j → ∞.
inline double characteristic_length(double r_i, double r_j) {
  return 4.0 * r_i * r_j / (r_i + r_j);
}
/// L_c against a rigid wall: lim_{R_j→∞} characteristic_length(R_i, R_j) = 4 R_i.
inline double characteristic_length_wall(double r_i) {
  return 4.0 * r_i;
}

}  // namespace ratchet
