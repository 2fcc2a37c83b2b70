// Clipping a convex polygon by a half-plane: the step the overlap routines and the Voronoi
// generator share.
#pragma once

#include <span>
#include <vector>

#include "ratchet/sim/core/math.h"

namespace ratchet {

/// The part of convex polygon `in` (counter-clockwise) with n·x ≤ d, into `out` (which may be empty
/// afterwards). A vertex exactly on the line is kept and produces no duplicate. At most
/// 2·ConvexPolygon::kMaxVertices + 1 input vertices.
void clip_half_plane(std::span<const Vec2> in, const Vec2& n, double d, std::vector<Vec2>& out);

}  // namespace ratchet
