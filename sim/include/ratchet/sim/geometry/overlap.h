// The overlap of two convex grains, and of a grain with a wall (half-plane): area, centroid, the
// points where the boundaries cross, and the contact normal and tangent (MODEL.md, Contact).
#pragma once

#include <array>
#include <cstdint>

#include "ratchet/sim/geometry/polygon.h"

namespace ratchet {

/// Which case of overlap occurred. Kinds Touching, Containment and Degenerate are the reports of a
/// case whose normal cannot be trusted: their `normal` is the documented fallback.
enum class OverlapKind : std::uint8_t {
  kSeparate,       ///< no common interior
  kTouching,       ///< a common area below what doubles resolve (area ≤ area_tolerance): no force
  kContact,        ///< two boundary crossings; the contact line is the chord between them
  kMultiCrossing,  ///< more than two crossings; the normal comes from the sum over chains
  kContainment,    ///< one polygon inside the other (within rounding): a numerical failure in DEM
  kDegenerate,     ///< crossings, but their chain sum vanishes: the normal is the fallback
};

const char* to_string(OverlapKind kind);

/// A stretch of the second polygon's boundary that lies inside the first one, from the crossing
/// where it enters to the one where it leaves (counter-clockwise around the overlap).
struct OverlapChain {
  Vec2 start;  ///< relative to the first body's centroid, world axes (unit: ℓ)
  Vec2 end;
};

/// The result of an overlap query between body a (first argument) and body b.
/// All points are relative to a's centroid, in world axes: the absolute position is pose_a.r + p.
/// Keeping them relative keeps lever arms exact when the bodies sit far from the origin.
struct Overlap {
  static constexpr int kMaxStoredChains = 4;

  OverlapKind kind = OverlapKind::kSeparate;
  double area = 0.0;              ///< overlap area (unit: ℓ²)
  Vec2 centroid = Vec2::Zero();   ///< overlap centroid relative to a's centroid (unit: ℓ)
  Vec2 normal = Vec2(1.0, 0.0);   ///< unit contact normal; the normal force on a points along +normal
  Vec2 tangent = Vec2(0.0, 1.0);  ///< ẑ × normal
  int crossings = 0;              ///< number of points where the two boundaries cross
  int chain_count = 0;            ///< number of chains (crossings / 2)
  /// The first min(chain_count, kMaxStoredChains) chains; the rest of the array is not set.
  std::array<OverlapChain, kMaxStoredChains> chains;

  /// True for the kinds whose normal is the chord normal (kContact, kMultiCrossing).
  bool normal_is_reliable() const {
    return kind == OverlapKind::kContact || kind == OverlapKind::kMultiCrossing;
  }
  /// Length of the contact line for a single chain, |I2 − I1| (unit: ℓ).
  double chord_length() const { return chain_count > 0 ? (chains[0].end - chains[0].start).norm() : 0.0; }
};

/// Tolerances of the overlap routines, all relative to the larger bounding radius s of the pair.
struct OverlapTolerance {
  /// Overlap edges shorter than this × s are ignored when counting crossings (rounding debris).
  static constexpr double kLength = 64.0 * 2.220446049250313e-16;
  /// Areas up to this × s² are "touching": below what the arithmetic resolves.
  static constexpr double kArea = 16.0 * 2.220446049250313e-16;
  /// An overlap holding this fraction of the smaller polygon is "containment".
  static constexpr double kContainment = 1.0 - 1e-10;
};

/// Overlap of polygon a at pose pa with polygon b at pose pb.
///
/// Fallback normal (kinds Touching without a chord, Containment, Degenerate): the unit vector from
/// b's centroid to a's, or +x when the centroids coincide.
///
/// Method: b is brought into a's body frame and clipped (Sutherland–Hodgman) by a's edge lines,
/// starting from the edge facing b and skipping every line that cannot cut (tested against b's
/// bounding circle until a line has cut, then against the box of what is left).
/// Each overlap vertex remembers which polygon its outgoing edge belongs to; a crossing is where
/// that owner changes. a's lines are exact in its own frame, so only b's vertices carry the
/// rounding of the transform.
///
/// On a processor with AVX-512 (F, DQ, VL and BMI2), or else with AVX2 (and BMI1/2), pairs of at
/// most 8 vertices each take a vectorised copy of the same steps, which hands every case outside
/// its common path to the scalar code; with AVX2, so do pairs of at most 16 vertices each. Its operations and
/// their order are the scalar path's, so the result is bitwise the same on every machine (tested);
/// RATCHET_SIMD=off in the environment turns the vector paths off.
Overlap overlap(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb);

/// overlap() of two pairs at once: {overlap(a0, pa0, b0, pb0), overlap(a1, pa1, b1, pb1)}, bit for
/// bit. On the AVX2 path the two pairs' steps are interleaved, so that the chain
/// of dependent operations of one (its facing line, the clip by it, the next clip) runs beside the
/// other's; a loop over many pairs takes less time per pair calling this for two at a time than
/// calling overlap() for each (`ratchet bench contacts` measures both). Elsewhere it is two
/// overlap() calls.
std::array<Overlap, 2> overlap_two(const ConvexPolygon& a0, const Pose& pa0, const ConvexPolygon& b0,
                                   const Pose& pb0, const ConvexPolygon& a1, const Pose& pa1,
                                   const ConvexPolygon& b1, const Pose& pb1);

/// The same overlap by the portable scalar path alone: the reference the vectorised path is
/// tested against.
Overlap overlap_scalar(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb);

/// Which path overlap() takes for small pairs on this machine: "avx512", "avx2" or "scalar".
const char* overlap_path();

/// A lower bound on the distance between polygon a at pa and polygon b at pb (unit: ℓ), for a
/// contact loop that wants to know how long a pair will surely stay apart. It is the clearance of
/// each polygon beyond the other's facing edge (the edge whose outward normal is most nearly along
/// the centre line), the larger of the two, less a margin that covers its rounding; 0 when neither
/// of those two edges separates the polygons (a separating edge elsewhere is not looked for). One
/// pass over each polygon's normals and vertices.
double separation_bound(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb);

/// A rigid wall: the solid half-plane {x : normal·x ≤ offset}; `normal` (unit) points out of the
/// solid, into the box.
struct HalfPlane {
  Vec2 normal = Vec2(0.0, 1.0);
  double offset = 0.0;  ///< (unit: ℓ)
};

/// Overlap of polygon a at pose pa with a wall. The normal is the wall normal (MODEL.md, Walls);
/// the one chain is the part of the wall line inside the grain.
Overlap overlap(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall);

}  // namespace ratchet
