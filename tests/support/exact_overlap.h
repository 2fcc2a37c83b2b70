// The exact reference for overlap tests: CGAL's exact kernel (Epeck) and its Boolean set
// operations on the two polygons placed exactly as the doubles say (x = r + R(c, s) v, computed
// without rounding from the stored r, c, s and v).
#pragma once

#include "ratchet/sim/geometry/overlap.h"

namespace ratchet::testing {

struct ExactOverlap {
  double area = 0.0;             ///< exact area, rounded once
  Vec2 centroid = Vec2::Zero();  ///< relative to a's centroid, like Overlap::centroid
  int crossings = 0;             ///< owner changes around the exact overlap boundary
  bool shared_boundary = false;  ///< some overlap edge lies on both boundaries (degenerate)
  bool empty = true;
};

ExactOverlap exact_overlap(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb);

}  // namespace ratchet::testing
