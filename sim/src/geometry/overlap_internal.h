// What the polygon–polygon overlap paths share: the portable scalar clipper and the AVX2 one
// (overlap.cpp), and the AVX-512 one (overlap_avx512.cpp). The vector paths must give bitwise the
// scalar result, so the part after clipping — chains to normal, tangent and kind — is one inline
// function they all call.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include "ratchet/sim/geometry/overlap.h"

namespace ratchet::overlap_detail {

struct Chains {
  int count = 0;
  Vec2 sum = Vec2::Zero();  // Σ (end − start) over subject stretches
  OverlapChain stored[Overlap::kMaxStoredChains];
};

inline Vec2 fallback_normal(const Vec2& from_b_to_a) {
  const double l = from_b_to_a.norm();
  return l > 0.0 ? Vec2(from_b_to_a / l) : Vec2(1.0, 0.0);
}

inline void set_normal(Overlap& o, const Vec2& n_world) {
  o.normal = n_world;
  o.tangent = perp(n_world);
}

/// What both paths compute of a pair before clipping, in one place: their results are bitwise the
/// same only while these expressions are.
struct PairFrame {
  Vec2 dr_world;    ///< b's centroid from a's, world axes (exact for nearby bodies)
  double ra, rb;    ///< bounding radii
  double drx, dry;  ///< dr_world in a's body frame
  Rot rel;          ///< b's rotation seen from a
  double s, tol;    ///< the larger bounding radius, and the debris length
};

/// Fills `f`; false (with only dr_world, ra and rb set) when the bounding circles do not meet.
inline bool frame_pair(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                       PairFrame& f) {
  f.dr_world = pb.r - pa.r;
  f.ra = a.bounding_radius(), f.rb = b.bounding_radius();
  const double reach = f.ra + f.rb;
  if (f.dr_world.squaredNorm() > reach * reach) return false;
  const Vec2 dr = pa.q.apply_inv(f.dr_world);
  f.drx = dr.x(), f.dry = dr.y();
  f.rel = pa.q.relative(pb.q);
  f.s = std::max(f.ra, f.rb);
  f.tol = OverlapTolerance::kLength * f.s;
  return true;
}

/// Normal, tangent and kind of an overlap whose area (> 0) and centroid are already in `out`, from
/// its chain count and chain sum (in a's body frame). s is the larger bounding radius, tol the
/// debris length.
[[gnu::always_inline]] inline void finish_normal_and_kind(Overlap& out, int count, const Vec2& sum,
                                                          const ConvexPolygon& a, const Pose& pa,
                                                          const ConvexPolygon& b, const Vec2& dr_world,
                                                          double s, double tol) {
  // The chain sum is the integral of b's outward normal over its boundary inside a (rotated by
  // −90°): it points from b into a, and reduces to the chord normal for one chain.
  const double sum_len = sum.norm();
  const bool have_chord = count > 0 && sum_len > tol;
  if (have_chord)
    set_normal(out, pa.q.apply(Vec2(perp_cw(sum) / sum_len)));
  else
    set_normal(out, fallback_normal(-dr_world));

  if (out.area <= OverlapTolerance::kArea * s * s) {
    out.kind = OverlapKind::kTouching;
  } else if (count == 0 || out.area >= OverlapTolerance::kContainment * std::min(a.area(), b.area())) {
    out.kind = OverlapKind::kContainment;
    set_normal(out, fallback_normal(-dr_world));
  } else if (!have_chord) {
    out.kind = OverlapKind::kDegenerate;
  } else {
    out.kind = count == 1 ? OverlapKind::kContact : OverlapKind::kMultiCrossing;
  }
}

/// The vector paths' one-chain case, from the owner bits of an n-gon (bit k: the owner of edge
/// k → k+1, 1 for a clipping line): true when the owner changes exactly twice, from the clipper
/// to b at vertex `start` and back at vertex `end` (the vertices area_centroid would name).
constexpr bool one_chain(unsigned owner, int n, int& start, int& end) {
  const unsigned all = (1u << n) - 1u;
  const unsigned prev = ((owner << 1) | (owner >> (n - 1))) & all;  // bit k: the owner of edge k − 1
  const unsigned changed = prev ^ (owner & all), ms = prev & ~owner & all, me = ~prev & owner & all;
  const unsigned rest = changed & (changed - 1);  // (no popcount: the AVX2 path has no POPCNT target)
  start = 31 - __builtin_clz(ms | 1u), end = 31 - __builtin_clz(me | 1u);
  return changed != 0 && rest != 0 && (rest & (rest - 1)) == 0;
}

// The run of inside vertices of an n-gon (n ≤ 64) cut by a line, from the bits of its vertices
// outside the line (neither none nor all): the entering edge e (vertex e outside, e + 1 not), the
// leaving edge l, and the inside vertices e + 1 … l, `run` of them, cyclically. The edges are
// where the bit changes, found with a rotate, an and and a count of trailing zeros. `single` is
// false when rounding made more than one outside run (then e and l are the first of each).
struct InsideRun {
  int enter, leave, run;
  bool single;
};

[[gnu::always_inline]] constexpr InsideRun inside_run(std::uint64_t out_mask, int n) {
  const std::uint64_t all = n == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << n) - 1;
  const std::uint64_t next = ((out_mask >> 1) | (out_mask << (n - 1))) & all;  // bit i: vertex i+1 outside
  const std::uint64_t enters = out_mask & ~next, leaves = ~out_mask & next & all;
  InsideRun r{};
  r.enter = __builtin_ctzll(enters);
  r.leave = __builtin_ctzll(leaves);
  r.single = (enters & (enters - 1)) == 0;
  r.run = r.leave - r.enter;
  r.run += r.run <= 0 ? n : 0;
  return r;
}

/// inside_run and one_chain for 3 ≤ n ≤ 8, read from tables that they built: the vector paths'
/// bit work on a clip's outside mask or a polygon's owner bits is then a load per field (35
/// instructions a pair fewer in the AVX2 path, callgrind).
struct SmallPolygonTables {
  // One byte a field, so that a lookup is a load per field with no unpacking.
  struct Run {
    std::uint8_t enter, leave, run, single;
  };
  struct Chain {
    std::uint8_t start, end, one;
  };
  Run runs[6][256];      // [n − 3][mask]; zeros for an empty or full mask
  Chain chains[6][256];  // [n − 3][owner]
  constexpr SmallPolygonTables() : runs{}, chains{} {
    for (int n = 3; n <= 8; ++n)
      for (unsigned m = 0; m < (1u << n); ++m) {
        if (m != 0 && m + 1 != (1u << n)) {
          const InsideRun r = inside_run(m, n);
          runs[n - 3][m] = {static_cast<std::uint8_t>(r.enter), static_cast<std::uint8_t>(r.leave),
                            static_cast<std::uint8_t>(r.run), static_cast<std::uint8_t>(r.single)};
        }
        int start = 0, end = 0;
        const bool one = one_chain(m, n, start, end);
        chains[n - 3][m] = {static_cast<std::uint8_t>(start), static_cast<std::uint8_t>(end),
                            static_cast<std::uint8_t>(one)};
      }
  }
};
inline constexpr SmallPolygonTables kSmallPolygon{};

/// inside_run(out_mask, n) for 3 ≤ n ≤ 8 and out_mask < 2ⁿ, neither 0 nor 2ⁿ − 1.
inline InsideRun inside_run_small(unsigned out_mask, int n) {
  const SmallPolygonTables::Run& r = kSmallPolygon.runs[n - 3][out_mask];
  return {r.enter, r.leave, r.run, r.single != 0};
}

/// one_chain(owner, n, start, end) for 3 ≤ n ≤ 8 and owner < 2ⁿ.
inline bool one_chain_small(unsigned owner, int n, int& start, int& end) {
  const SmallPolygonTables::Chain& c = kSmallPolygon.chains[n - 3][owner];
  start = c.start, end = c.end;
  return c.one != 0;
}

/// Bits of a's lines (bit k: line k, 0 ≤ k < na ≤ 64) rotated so that bit 0 is line `first`: the
/// order the clips visit them in. The branch on first = 0 keeps the shift below 64; a branch-free
/// form with two shifts measured no faster (87.2 against 85.7 ns a pair, minima of 20 runs).
inline std::uint64_t rotate_lines(std::uint64_t lines, int first, int na) {
  const std::uint64_t all = na == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << na) - 1;
  return first == 0 ? lines : ((lines >> first) | (lines << (na - first))) & all;
}

/// How far outside a line of a (in a's frame) a vertex of b must be for the scalar clipper's box
/// test to fail for certain, so that the vector paths may clip where it would: ra and rb are the
/// bounding radii. The box test computes B = nx·cx + ny·cy + |nx|·ex + |ny|·ey from the box's
/// centre and half extents; B ≤ c with the exact support S of the box ≥ n·v for every vertex v.
/// With M a bound on |c| and on every coordinate (b lies within |dr| + r_b ≤ r_a + 2 r_b of a's
/// centroid, |c| ≤ r_a), |B − S| ≤ 19 u M and the computed distance of a vertex is within 8 u M of
/// n·v − c (u the unit roundoff). So a box inside the line bounds every computed distance by
/// 27 u M; this is more than twice that.
inline double sure_outside(double ra, double rb) {
  return 64.0 * (std::numeric_limits<double>::epsilon() / 2) * 2.0 * (ra + rb);
}

/// Chains (in a's body frame, relative to its centroid), normal, tangent and kind of an overlap
/// whose area (> 0) and centroid are already in `out`.
inline void finish_overlap(Overlap& out, const Chains& ch, const ConvexPolygon& a, const Pose& pa,
                           const ConvexPolygon& b, const Vec2& dr_world, double s, double tol) {
  out.crossings = 2 * ch.count;
  out.chain_count = ch.count;
  for (int c = 0; c < std::min(ch.count, Overlap::kMaxStoredChains); ++c)
    out.chains[c] = {pa.q.apply(ch.stored[c].start), pa.q.apply(ch.stored[c].end)};
  finish_normal_and_kind(out, ch.count, ch.sum, a, pa, b, dr_world, s, tol);
}

/// The same for the common case of one chain from `start` to `end`, which stay in registers: built
/// into a Chains in memory and read back as one 256-bit load, they stalled the store forwarding
/// (about 6 % of the AVX2 path's time, perf).
[[gnu::always_inline]] inline void finish_overlap_one(Overlap& out, const Vec2& start, const Vec2& end,
                                                      const ConvexPolygon& a, const Pose& pa,
                                                      const ConvexPolygon& b, const Vec2& dr_world, double s,
                                                      double tol) {
  out.crossings = 2;
  out.chain_count = 1;
  out.chains[0] = {pa.q.apply(start), pa.q.apply(end)};
  finish_normal_and_kind(out, 1, Vec2(end - start), a, pa, b, dr_world, s, tol);
}

/// The grain–wall overlap by the general clip alone, for every case: the reference that
/// overlap(a, pa, wall)'s common-case path is tested against, bit for bit.
Overlap overlap_wall_general(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall);

/// overlap(a, pa, wall)'s common path in AVX2 registers alone: true with the result in `out` (a
/// default Overlap) when it takes the case, false otherwise (and on a processor without AVX2).
bool overlap_wall_lanes(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall, Overlap& out);

/// True when this processor runs the AVX-512 path and RATCHET_SIMD is not "off".
bool avx512_enabled();
/// True when this processor has AVX2, BMI1 and BMI2 and RATCHET_SIMD is not "off".
bool avx2_enabled();

/// The scalar path's common path in AVX2 registers (b into a's frame, the facing and reaching
/// lines, the clips of polygons of up to 8 vertices, area, centroid and the one chain), for a pair
/// of at most 16 vertices each (its prologue on two registers a coordinate up to 8, on four
/// above); every other pair, and any case off that path, runs through the scalar code. Takes every
/// case, and its result is the scalar code's bit for bit. Only for a processor with AVX2
/// (avx2_enabled()); `out` is a default Overlap.
void overlap_avx2(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                  Overlap& out);
/// overlap_avx2's path for a pair with more than 8 vertices in one polygon and at most 16 in each:
/// false, with `out` (a default Overlap) untouched, when the scalar code must decide.
bool overlap_avx2_wide(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                       Overlap& out);
/// overlap_avx2 for a pair known to have at most 8 vertices each, returning the result: what
/// overlap() calls on an AVX2 processor without AVX-512.
Overlap overlap_avx2_small(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb);
/// overlap_avx2_small for two pairs at once, out0 for (a0, b0) and out1 for (a1, b1), both default
/// Overlaps: the two pairs' stages interleaved, each result bitwise overlap_avx2_small's. What
/// overlap_two() and the engine's contact loop call.
void overlap_two_avx2_small(const ConvexPolygon& a0, const Pose& pa0, const ConvexPolygon& b0,
                            const Pose& pb0, const ConvexPolygon& a1, const Pose& pa1,
                            const ConvexPolygon& b1, const Pose& pb1, Overlap& out0, Overlap& out1);
/// Whether overlap() takes pairs of at most 8 vertices each to overlap_avx2_small here (decided
/// once: AVX2 without AVX-512, and RATCHET_SIMD not "off").
bool small_pairs_take_avx2();

/// The AVX-512 path, for a pair of at most 8 vertices each. It takes only the common path of the
/// scalar clipper and returns false, with `out` untouched, for every other case: a clip that leaves
/// more than 8 vertices or more than one outside run, a line within rounding of a vertex where the
/// scalar code might skip it, a boundary whose crossings are not one simple chain, an area too
/// small to divide by, a non-finite value. The caller then runs the scalar code. For every case it
/// does take, its result is the scalar code's, bit for bit.
bool overlap_avx512(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                    Overlap& out);

}  // namespace ratchet::overlap_detail
