// A fixed-seed set of realistic grain pairs: neighbouring cells of a Voronoi sample, each turned a
// little about its centroid and pushed to a small overlap depth. The benchmark and the accuracy
// tests draw from the same set, so a speed claim and a correctness claim speak of the same pairs.
#pragma once

#include <cstdint>
#include <vector>

#include "ratchet/sim/geometry/voronoi.h"

namespace ratchet {

struct GrainPair {
  int a = 0, b = 0;  ///< indices into the sample's grains
  Pose pa, pb;
  double depth = 0.0;  ///< the overlap depth reached, area / chord length (unit: ℓ)
};

struct PairSetDef {
  std::uint64_t seed = 7;
  int count = 1000;                       ///< pairs to make (neighbour pairs are reused with new turns)
  double max_turn = 0.05235987755982988;  ///< each grain turned uniformly in ±this (rad; default 3°)
  double min_depth = 0.001;               ///< depth as a fraction of the pair's size sqrt((A_a + A_b)/2)
  double max_depth = 0.01;
  Vec2 offset = Vec2::Zero();  ///< added to every position (to test far-from-origin placement)
};

/// Neighbouring pairs (sharing a Voronoi edge) in index order, turned and pushed as `def` says.
std::vector<GrainPair> make_pair_set(const VoronoiSample& sample, const PairSetDef& def);

}  // namespace ratchet
