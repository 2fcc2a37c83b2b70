// Bitwise equality of two overlap results: every field a caller can read, compared as bits (so
// that −0.0 and +0.0, or two NaNs, are told apart or matched exactly).
#pragma once

#include <algorithm>
#include <cstring>

#include "ratchet/sim/geometry/overlap.h"

namespace ratchet::testing {

inline bool bitwise_same(double x, double y) {
  return std::memcmp(&x, &y, sizeof x) == 0;
}

inline bool bitwise_same(const Vec2& x, const Vec2& y) {
  return bitwise_same(x.x(), y.x()) && bitwise_same(x.y(), y.y());
}

inline bool bitwise_same(const Overlap& x, const Overlap& y) {
  if (x.kind != y.kind || x.crossings != y.crossings || x.chain_count != y.chain_count) return false;
  if (!bitwise_same(x.area, y.area) || !bitwise_same(x.centroid, y.centroid) ||
      !bitwise_same(x.normal, y.normal) || !bitwise_same(x.tangent, y.tangent))
    return false;
  for (int c = 0; c < std::min(x.chain_count, Overlap::kMaxStoredChains); ++c)
    if (!bitwise_same(x.chains[c].start, y.chains[c].start) ||
        !bitwise_same(x.chains[c].end, y.chains[c].end))
      return false;
  return true;
}

}  // namespace ratchet::testing
