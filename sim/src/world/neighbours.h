// Verlet neighbour list over a cell grid (private to sim/src/world).
//
// Candidate pairs are the pairs whose bounding circles, grown by the skin, overlap. Bounding
// circles are centred on the centroids, so turning a grain never changes them: only translation
// can make a pair missed, and the list is rebuilt when the two largest displacements since the
// last build add up to more than the skin.
//
// The list is a superset of the overlapping pairs, kept sorted by pair key; a pair outside the
// true overlap contributes an exact zero to every sum, so results do not depend on the skin.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "ratchet/sim/core/math.h"

namespace ratchet::detail {

/// An ordered pair of grain ids in one 64-bit key (i < j), as Box2D's B2_SHAPE_PAIR_KEY.
inline std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) {
  return (std::uint64_t{i} << 32) | j;
}
inline std::uint32_t key_first(std::uint64_t k) {
  return static_cast<std::uint32_t>(k >> 32);
}
inline std::uint32_t key_second(std::uint64_t k) {
  return static_cast<std::uint32_t>(k & 0xffffffffu);
}

struct NeighbourList {
  double skin = 0.0;                ///< (unit: ℓ)
  std::vector<std::uint64_t> keys;  ///< candidate pairs, sorted
  std::vector<Vec2> built_at;       ///< centroids at the last build
  /// Per grain, the pairs it belongs to, in key order, so that every grain sums its contact forces
  /// in a fixed order whatever the thread count. Those where grain i is the second member come
  /// first in that order, and are the pair indices second[second_offset[i] .. second_offset[i+1]);
  /// then those where it is the first, which are the keys [first[i], first[i+1]) (keys are sorted).
  std::vector<std::uint32_t> first, second_offset, second;
  std::int64_t builds = 0;

  /// Rebuilds from the current centroids and bounding radii.
  void build(std::span<const Vec2> centroid, std::span<const double> radius);
  /// Whether some pair could have come closer than the list knows, in parts for threads that each
  /// see their own grains: the two largest squared displacements since the build (NaN never
  /// counts), gathered with farthest() over ranges of grains and merged with add(); stale_after()
  /// then says whether the list is stale (or the skin is 0: a rebuild every step).
  struct Farthest {
    double d1 = 0.0, d2 = 0.0;
    void add(double d);
  };
  /// `down`: from end − 1 to begin (World::Impl::walks_down); the two largest are the same.
  void farthest(std::span<const Vec2> centroid, std::size_t begin, std::size_t end, bool down,
                Farthest& f) const;
  bool stale_after(std::span<const Vec2> centroid, const Farthest& f) const;
};

}  // namespace ratchet::detail
