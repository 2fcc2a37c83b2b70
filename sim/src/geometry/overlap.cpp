// Overlap of convex polygons by Sutherland–Hodgman clipping in the first polygon's body frame.
//
// [SECTION] Clip buffer and one clip
// [SECTION] Area, centroid, crossings and chains
// [SECTION] Polygon–polygon
// [SECTION] AVX2 prologue
// [SECTION] AVX2 clips in registers
// [SECTION] Separation bound
// [SECTION] Polygon–half-plane
// [SECTION] Public half-plane clip
//
// The inner loops work on plain x[] / y[] arrays rather than Eigen vectors: on GCC 12 the scalarised
// Eigen expressions cost about three times the instructions (measured with callgrind), and this is
// the hottest code of the engine. Eigen types are used at the interface.
//
// Rejected alternatives: a world-frame clipper pays a transform of both polygons and loses the
// exactness of a's lines (`ratchet bench contacts` row (b): ~1.5× this one's time). O'Rourke's
// linear-time convex intersection in doubles was reported (foundation issue) to return
// whole-polygon areas on near-degenerate contacts and to run 5× slower; not tried here.
#include "ratchet/sim/geometry/overlap.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include "geometry/overlap_internal.h"
#include "ratchet/sim/geometry/clip.h"

namespace ratchet {

const char* to_string(OverlapKind kind) {
  switch (kind) {
    case OverlapKind::kSeparate:
      return "separate";
    case OverlapKind::kTouching:
      return "touching";
    case OverlapKind::kContact:
      return "contact";
    case OverlapKind::kMultiCrossing:
      return "multi-crossing";
    case OverlapKind::kContainment:
      return "containment";
    case OverlapKind::kDegenerate:
      return "degenerate";
  }
  return "?";
}

namespace {

using overlap_detail::Chains;
using overlap_detail::fallback_normal;
using overlap_detail::finish_overlap;
using overlap_detail::inside_run;
using overlap_detail::InsideRun;
using overlap_detail::set_normal;

// [SECTION] Clip buffer and one clip

// Each clip adds at most one vertex on the fast path, and at most one per sign change on the
// general one; this holds any pair of polygons of kMaxVertices with room to spare.
constexpr int kCapacity = 4 * ConvexPolygon::kMaxVertices + 4;

// owner[i] says whose boundary the edge i → i+1 lies on: the polygon being clipped (kSubject) or a
// clipping line (kClipper).
enum Owner : std::uint8_t { kSubject = 0, kClipper = 1 };

// A polygon being clipped. Index n repeats vertex 0 (a sentinel, set by close()), so that loops over
// edges read i + 1 without a wrap-around branch. The arrays are not initialised: every entry is
// written before it is read.
struct ClipPoly {
  int n = 0;
  double x[kCapacity + 1];
  double y[kCapacity + 1];
  std::uint8_t owner[kCapacity + 1];
  void close() {
    x[n] = x[0];
    y[n] = y[0];
    owner[n] = owner[0];
  }
  void push(double px, double py, int own) {
    x[n] = px;
    y[n] = py;
    owner[n] = static_cast<std::uint8_t>(own);
    ++n;
  }
};

// The general clip, for the rare input whose distances change sign more than twice around the
// polygon (rounding on edges that lie along the line). Keeps d ≤ 0; a vertex exactly on the line
// stays and produces no intersection next to it. Branch-free: comparisons are combined with & and |,
// and a candidate is always written and then kept or overwritten.
void clip_general(const ClipPoly& in, const double* d, ClipPoly& out) {
  int m = 0;
  for (int i = 0; i < in.n; ++i) {
    const double di = d[i], dj = d[i + 1];
    const int keep = di <= 0.0;
    const int neg_i = di<0.0, pos_j = dj> 0.0;
    const int crosses = (neg_i & pos_j) | ((di > 0.0) & (dj < 0.0));
    const int own = in.owner[i];
    out.x[m] = in.x[i];
    out.y[m] = in.y[i];
    out.owner[m] = static_cast<std::uint8_t>(own | ((di == 0.0) & pos_j));  // on the line, leaving
    m += keep;
    const double t = di / ((di - dj) * crosses + (1 - crosses));  // denominator 1 when discarded
    out.x[m] = in.x[i] + t * (in.x[i + 1] - in.x[i]);
    out.y[m] = in.y[i] + t * (in.y[i + 1] - in.y[i]);
    out.owner[m] = static_cast<std::uint8_t>(own | neg_i);
    m += crosses;
  }
  out.n = m;
  if (m > 0) out.close();
}

// An axis-aligned box: a cheap, tight test of whether a line can cut what it holds.
struct Box {
  double lx, hx, ly, hy;  // bounds, while being built
  double cx, cy, ex, ey;  // centre and half extents, after finish()
  void reset(double x, double y) { lx = hx = x, ly = hy = y; }
  void add(double x, double y) {
    lx = std::min(lx, x), hx = std::max(hx, x);
    ly = std::min(ly, y), hy = std::max(hy, y);
  }
  void finish() { cx = 0.5 * (lx + hx), cy = 0.5 * (ly + hy), ex = 0.5 * (hx - lx), ey = 0.5 * (hy - ly); }
  static Box of(const ClipPoly& p) {
    Box b;
    b.reset(p.x[0], p.y[0]);
    for (int i = 1; i < p.n; ++i) b.add(p.x[i], p.y[i]);
    b.finish();
    return b;
  }
  // True when the whole box satisfies nx·x + ny·y ≤ c.
  bool inside(double nx, double ny, double c) const {
    return nx * cx + ny * cy + std::abs(nx) * ex + std::abs(ny) * ey <= c;
  }
};

enum class Clip { kUncut, kCut, kEmpty };

// Clips *cur by the half-plane nx·x + ny·y ≤ c into *tmp and swaps the two; when it cuts, `box`
// receives the bounds of what is left (when it does not, neither the polygon nor `box` change).
//
// A convex polygon has one run of vertices outside a line, entered and left through two edges: the
// fast path finds them in the distance pass and copies the inside run between the two
// intersections (two divisions in all). Vertices on the line count as inside; the intersection
// next to such a vertex coincides with it, and the zero-length edge that makes is ignored by
// find_chains. Each loop here has a data-dependent trip count, whose exit the branch predictor
// misses about once: so there are only two, and no data-dependent branch inside them.
// (FLOPS: 3 per vertex, then 6 per intersection.) Forced inline: GCC 12 otherwise keeps it a call
// with a six-register prologue and cur/tmp in memory, about 35 instructions a clip (callgrind).
//
// clip_known is the clip once the distances d[0 … n−1] of *cur's vertices from the line are known,
// with (for n ≤ 64) bit i of `out_mask` set when vertex i is outside (d[i] > 0; d has room for
// d[n]); clip_line computes them first.
[[gnu::always_inline]] inline Clip clip_known(ClipPoly*& cur, ClipPoly*& tmp, double* d,
                                              std::uint64_t out_mask, Box& box) {
  ClipPoly& in = *cur;
  const int n = in.n;
  int changes = 0, enter = 0, leave = 0, run = 0;
  if (n <= 64) {
    const std::uint64_t all = n == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << n) - 1;
    if (out_mask == 0) return Clip::kUncut;  // nothing outside: the line does not cut
    if (out_mask == all) {
      in.n = 0;
      return Clip::kEmpty;
    }
    const InsideRun r = inside_run(out_mask, n);
    enter = r.enter, leave = r.leave, run = r.run;
    changes = r.single ? 2 : 4;  // one entering edge, or more (rounding)
  } else {
    int outside = 0;
    for (int i = 0; i < n; ++i) outside += d[i] > 0.0;
    if (outside == 0) return Clip::kUncut;
    if (outside == n) {
      in.n = 0;
      return Clip::kEmpty;
    }
    changes = 4;  // polygons beyond 64 vertices (only after many clips) take the general path
  }
  d[n] = d[0];
  ClipPoly& out = *tmp;
  if (changes != 2) {
    if (2 * n > kCapacity) {  // the general clip makes at most 2n vertices; unreachable in practice
      in.n = 0;
      return Clip::kEmpty;
    }
    clip_general(in, d, out);
    if (out.n > 0) box = Box::of(out);
  } else {
    // The copy works on local bounds and restrict pointers: through `out`, `in` and `box` as
    // references GCC cannot rule out aliasing and stores and reloads the box and out.n on every
    // vertex (26 instructions a vertex instead of 12, callgrind).
    const double* __restrict ix = in.x;
    const double* __restrict iy = in.y;
    const std::uint8_t* __restrict io = in.owner;
    double* __restrict ox = out.x;
    double* __restrict oy = out.y;
    std::uint8_t* __restrict oo = out.owner;
    const int e1 = enter + 1;
    const double ti = d[enter] / (d[enter] - d[e1]);  // d[enter] > 0 ≥ d[e1]
    const double xi = ix[enter] + ti * (ix[e1] - ix[enter]), yi = iy[enter] + ti * (iy[e1] - iy[enter]);
    ox[0] = xi, oy[0] = yi, oo[0] = io[enter];
    double lx = xi, hx = xi, ly = yi, hy = yi;
    int m = 1;
    int k = e1 == n ? 0 : e1;
    for (int r = 0; r < run; ++r) {  // inside vertices enter+1 … leave, cyclically
      const double px = ix[k], py = iy[k];
      ox[m] = px, oy[m] = py, oo[m] = io[k];
      lx = std::min(lx, px), hx = std::max(hx, px);
      ly = std::min(ly, py), hy = std::max(hy, py);
      ++m;
      ++k;
      k = k == n ? 0 : k;
    }
    const int l1 = leave + 1;
    const double to = d[leave] / (d[leave] - d[l1]);  // d[leave] ≤ 0 < d[l1]
    const double xo = ix[leave] + to * (ix[l1] - ix[leave]), yo = iy[leave] + to * (iy[l1] - iy[leave]);
    ox[m] = xo, oy[m] = yo, oo[m] = kClipper;
    ++m;
    box.lx = std::min(lx, xo), box.hx = std::max(hx, xo);
    box.ly = std::min(ly, yo), box.hy = std::max(hy, yo);
    box.finish();
    out.n = m;
    out.close();
  }
  std::swap(cur, tmp);
  return cur->n >= 3 ? Clip::kCut : Clip::kEmpty;
}

[[gnu::always_inline]] inline Clip clip_line(ClipPoly*& cur, ClipPoly*& tmp, double nx, double ny, double c,
                                             Box& box) {
  const ClipPoly& in = *cur;
  const int n = in.n;
  double d[kCapacity + 1];
  std::uint64_t out_mask = 0;
  if (n <= 64) {
    for (int i = 0; i < n; ++i) {
      d[i] = nx * in.x[i] + ny * in.y[i] - c;
      out_mask |= std::uint64_t(d[i] > 0.0) << i;
    }
  } else {
    for (int i = 0; i < n; ++i) d[i] = nx * in.x[i] + ny * in.y[i] - c;
  }
  return clip_known(cur, tmp, d, out_mask, box);
}

// [SECTION] Area, centroid, crossings and chains

// Fan around vertex 0, in coordinates relative to it. For a sliver with no resolvable area the
// centroid is the vertex mean, so it is never NaN.
//
// The same pass looks for the common case of the chains: exactly two owner changes, which make one
// chain from vertex `start` to vertex `end`. `simple` says whether that case holds; otherwise
// find_chains walks the boundary carefully.
struct Shape {
  double area = 0.0;
  Vec2 centroid = Vec2::Zero();
  bool simple = false;
  int start = 0, end = 0;
};

[[gnu::always_inline]] inline Shape area_centroid(const ClipPoly& p, double tol) {
  Shape s;
  // Locals and restrict pointers: through `p` and the returned `s` GCC cannot rule out aliasing,
  // and stores start and end and reloads p.n on every vertex (callgrind: 60 instructions a vertex).
  const int n = p.n;
  const double* __restrict vx = p.x;
  const double* __restrict vy = p.y;
  const std::uint8_t* __restrict po = p.owner;
  const double ox = vx[0], oy = vy[0];
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  int prev = po[n - 1], changes = 0, start = 0, end = 0;
  for (int k = 0; k < n; ++k) {
    const double px = vx[k] - ox, py = vy[k] - oy, qx = vx[k + 1] - ox, qy = vy[k + 1] - oy;
    const double w = px * qy - py * qx;  // 0 for k = 0 and k = n − 1: harmless
    a2 += w;
    cx += w * (px + qx);
    cy += w * (py + qy);
    const int o = po[k];
    start = prev > o ? k : start;  // clipper → subject (owners are 0 or 1)
    end = o > prev ? k : end;      // subject → clipper
    changes += prev != o;
    prev = o;
  }
  s.start = start, s.end = end;
  // With exactly two owner changes and a chord longer than the debris tolerance, neither run can be
  // all debris, so this is the chain find_chains would find (up to debris-sized end points).
  const double chx = vx[end] - vx[start], chy = vy[end] - vy[start];
  s.simple = changes == 2 && chx * chx + chy * chy > 16.0 * tol * tol;
  s.area = 0.5 * a2;
  // For a convex polygon every fan weight is ≥ 0 (up to rounding), so |c / a2| stays within twice
  // the polygon's extent once a2 is not denormal-small: the division cannot overflow.
  if (a2 > 1e-290) {
    s.centroid = Vec2(ox + cx / (3.0 * a2), oy + cy / (3.0 * a2));
  } else {
    double mx = 0.0, my = 0.0;
    for (int k = 0; k < n; ++k) mx += vx[k] - ox, my += vy[k] - oy;
    s.centroid = Vec2(ox + mx / n, oy + my / n);
  }
  return s;
}

// Walks the overlap boundary, ignoring edges shorter than `tol` (rounding debris such as the tiny
// edges that parallel touching boundaries leave), and collects the maximal runs of subject edges.
// The walk starts after a significant clipper edge, so that no run is split in two.
Chains find_chains(const ClipPoly& p, double tol) {
  Chains ch;
  const double tol2 = tol * tol;
  const int n = p.n;
  auto len2 = [&](int i) {
    const double ex = p.x[i + 1] - p.x[i], ey = p.y[i + 1] - p.y[i];
    return ex * ex + ey * ey;
  };
  int first = -1;
  for (int i = 0; i < n && first < 0; ++i)
    if (p.owner[i] == kClipper && len2(i) > tol2) first = i;
  if (first < 0) return ch;  // no clipper edge: b inside a
  bool in_run = false;
  Vec2 start = Vec2::Zero(), end = Vec2::Zero();
  for (int s = 1; s <= n; ++s) {
    int i = first + s;
    i -= (i >= n) ? n : 0;
    if (s < n && len2(i) <= tol2) continue;
    if (s < n && p.owner[i] == kSubject) {
      if (!in_run) in_run = true, start = Vec2(p.x[i], p.y[i]);
      end = Vec2(p.x[i + 1], p.y[i + 1]);
    } else if (in_run) {
      if (ch.count < Overlap::kMaxStoredChains) ch.stored[ch.count] = {start, end};
      ch.sum += end - start;
      ++ch.count;
      in_run = false;
    }
  }
  return ch;
}

}  // namespace

// [SECTION] Polygon–polygon

namespace {
void overlap_scalar_into(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                         Overlap& out);
}  // namespace

namespace {

// The vector paths this processor takes, asked once and kept here: avx512_enabled() and
// avx2_enabled() are calls into another file, each behind the guard of a function-local static
// (in bench step, 2.6 % of the time went to the two calls). Bit 0: AVX-512, bit 1: AVX2, bit 2:
// known. Relaxed atomics: every thread computes the same value.
std::atomic<unsigned> g_vector_paths{0};

[[gnu::noinline, gnu::cold]] unsigned find_vector_paths() {
  const unsigned p =
      4u | (overlap_detail::avx512_enabled() ? 1u : 0u) | (overlap_detail::avx2_enabled() ? 2u : 0u);
  g_vector_paths.store(p, std::memory_order_relaxed);
  return p;
}

inline unsigned vector_paths() {
  const unsigned p = g_vector_paths.load(std::memory_order_relaxed);
  return p != 0 ? p : find_vector_paths();
}

}  // namespace

bool overlap_detail::small_pairs_take_avx2() {
  return (vector_paths() & 3u) == 2u;
}

namespace {

// overlap() for every case but a small pair on an AVX2 processor without AVX-512.
[[gnu::noinline]] Overlap overlap_other(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                                        const Pose& pb) {
  Overlap out;  // every return is `out`: no copy of its partly unset chains
  if (a.size() <= 16 && b.size() <= 16) {
    const unsigned paths = vector_paths();
    if ((paths & 1u) != 0 && a.size() <= 8 && b.size() <= 8 &&
        overlap_detail::overlap_avx512(a, pa, b, pb, out))
      return out;
    if ((paths & 2u) != 0) {
      overlap_detail::overlap_avx2(a, pa, b, pb, out);
      return out;
    }
  }
  overlap_scalar_into(a, pa, b, pb, out);
  return out;
}

}  // namespace

Overlap overlap(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  // The common case straight to the AVX2 path, which builds the result in this function's return
  // slot: no copy, and no second check of the sizes (12 instructions a pair fewer, callgrind).
  if (a.size() <= 8 && b.size() <= 8 && overlap_detail::small_pairs_take_avx2())
    return overlap_detail::overlap_avx2_small(a, pa, b, pb);
  return overlap_other(a, pa, b, pb);
}

std::array<Overlap, 2> overlap_two(const ConvexPolygon& a0, const Pose& pa0, const ConvexPolygon& b0,
                                   const Pose& pb0, const ConvexPolygon& a1, const Pose& pa1,
                                   const ConvexPolygon& b1, const Pose& pb1) {
  // One named result, built in the return slot: a copy of the two just written would wait on
  // their stores.
  std::array<Overlap, 2> out;
  if (a0.size() <= 8 && b0.size() <= 8 && a1.size() <= 8 && b1.size() <= 8 &&
      overlap_detail::small_pairs_take_avx2()) {
    overlap_detail::overlap_two_avx2_small(a0, pa0, b0, pb0, a1, pa1, b1, pb1, out[0], out[1]);
  } else {
    out[0] = overlap(a0, pa0, b0, pb0);
    out[1] = overlap(a1, pa1, b1, pb1);
  }
  return out;
}

Overlap overlap_scalar(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  Overlap out;
  overlap_scalar_into(a, pa, b, pb, out);
  return out;
}

namespace {

// The scalar path once b is in a's frame (in *cur) and a's facing line and the lines b's bounding
// circle reaches are known: clip by those lines, then area, centroid, chains, normal and kind.
[[gnu::always_inline]] inline void clip_and_finish(const ConvexPolygon& a, const Pose& pa,
                                                   const ConvexPolygon& b, const overlap_detail::PairFrame& f,
                                                   ClipPoly* cur, ClipPoly* tmp, int facing,
                                                   std::uint64_t reach_mask, Overlap& out, double* facing_d,
                                                   std::uint64_t facing_mask) {
  const Vec2& dr_world = f.dr_world;
  const double s = f.s, tol = f.tol;
  const int na = a.size();
  const Vec2* an = a.normals().data();
  const double* ad = a.offsets().data();
  // The reaching lines in the order facing, facing + 1, …
  std::uint64_t todo = overlap_detail::rotate_lines(reach_mask, facing, na);
  // After the first cut, the box of what is left (a sliver for a shallow contact) says that a
  // reaching line cannot cut far more often than b's circle.
  bool cut = false;
  Box box{};
  if ((todo & 1) != 0) {
    // The facing line first, with the distances the caller computed (facing_d, facing_mask): no
    // line has cut yet, so there is no box to test.
    todo &= todo - 1;
    const Clip r = clip_known(cur, tmp, facing_d, facing_mask, box);
    if (r == Clip::kEmpty) {
      set_normal(out, fallback_normal(-dr_world));
      return;
    }
    cut = r == Clip::kCut;
  }
  while (todo != 0) {
    int k = facing + __builtin_ctzll(todo);
    todo &= todo - 1;
    k -= (k >= na) ? na : 0;
    const double nx = an[k].x(), ny = an[k].y(), c = ad[k];
    if (cut && box.inside(nx, ny, c)) continue;
    const Clip r = clip_line(cur, tmp, nx, ny, c, box);
    if (r == Clip::kEmpty) {
      set_normal(out, fallback_normal(-dr_world));
      return;
    }
    cut |= r == Clip::kCut;
  }

  const Shape shape = area_centroid(*cur, tol);
  out.area = std::max(shape.area, 0.0);
  out.centroid = pa.q.apply(shape.centroid);
  if (!(shape.area > 0.0)) {
    out.area = 0.0;
    set_normal(out, fallback_normal(-dr_world));
    return;
  }

  if (shape.simple)
    overlap_detail::finish_overlap_one(out, Vec2(cur->x[shape.start], cur->y[shape.start]),
                                       Vec2(cur->x[shape.end], cur->y[shape.end]), a, pa, b, dr_world, s,
                                       tol);
  else
    finish_overlap(out, find_chains(*cur, tol), a, pa, b, dr_world, s, tol);
}

// The scalar path; `out` is a default Overlap.
void overlap_scalar_into(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                         Overlap& out) {
  overlap_detail::PairFrame f;
  const bool meet = overlap_detail::frame_pair(a, pa, b, pb, f);
  const Vec2& dr_world = f.dr_world;
  if (!meet) {
    set_normal(out, fallback_normal(-dr_world));
    return;
  }
  const double rb = f.rb, drx = f.drx, dry = f.dry;
  const Rot rel = f.rel;

  // One pass over a's lines (FLOPS: 3 per line): the signed distance of b's centre from line k
  // gives the edge that faces b (the largest: it cuts b down to the overlap region at once, so the
  // later clips work on 3–5 vertices) and, in bit k of `reach_mask`, whether b's bounding circle
  // reaches across line k at all. Only those lines can cut (for a shallow contact, the facing line
  // and its two neighbours), so the clip loop below visits only them, by their bits.
  const int na = a.size();
  const Vec2* an = a.normals().data();
  const double* ad = a.offsets().data();
  int facing = 0;
  double best = -std::numeric_limits<double>::infinity();
  std::uint64_t reach_mask = 0;
  for (int k = 0; k < na; ++k) {
    const double v = an[k].x() * drx + an[k].y() * dry;
    facing = v > best ? k : facing;
    best = std::max(best, v);
    reach_mask |= std::uint64_t(v - ad[k] > -rb) << k;
  }

  // b in a's body frame, and its vertices' distances from the facing line (clip_line's, computed
  // here while the vertices are in registers).
  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  const int nb = b.size();
  const Vec2* bv = b.vertices().data();
  double facing_d[kCapacity + 1];
  std::uint64_t facing_mask = 0;
  {
    // Locals and restrict pointers, so that nothing is reloaded per vertex (FLOPS: 9 per vertex).
    const double rc = rel.c, rs = rel.s;
    const double fx = an[facing].x(), fy = an[facing].y(), fc = ad[facing];
    double* __restrict x = cur->x;
    double* __restrict y = cur->y;
    double* __restrict d = facing_d;
    std::uint8_t* __restrict owner = cur->owner;
    for (int k = 0; k < nb; ++k) {
      const double bx = bv[k].x(), by = bv[k].y();
      const double px = rc * bx - rs * by + drx, py = rs * bx + rc * by + dry;
      x[k] = px, y[k] = py;
      owner[k] = kSubject;
      d[k] = fx * px + fy * py - fc;
      facing_mask |= std::uint64_t(d[k] > 0.0) << k;
    }
  }
  cur->n = nb;
  cur->close();
  clip_and_finish(a, pa, b, f, cur, tmp, facing, reach_mask, out, facing_d, facing_mask);
}

}  // namespace

// [SECTION] AVX2 prologue
//
// The scalar path's common path in 256-bit registers, for polygons of at most 8 vertices (16 on
// four registers a coordinate, lanes_pair16): b's
// vertices into a's frame, the facing line and reaching lines of a, the distances of b's vertices
// from the facing line and the crossings on all of b's edges, then the clips in registers (next
// section). Each lane does the scalar code's operations in its order (no FMA), maxima are exact in
// any order, and the facing line is the first largest as in the scalar loop: bitwise the scalar
// result, for every pair. A pair off that path (13 of the 1914 of `ratchet bench contacts`) is
// run through the scalar code from the start, so that no scalar clip state is kept on the way.

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

// With BMI1/2 as well (every AVX2 processor has them): shlx and tzcnt for the clips' bit masks,
// 25 instructions a pair fewer (callgrind).
#define RATCHET_AVX2 __attribute__((target("avx2,bmi,bmi2")))

namespace {

using V4 = __m256d;

// Bit j of the result: the sign of lane j of m0, bit 4 + j that of m1.
RATCHET_AVX2 inline unsigned bits(V4 m0, V4 m1) {
  return static_cast<unsigned>(_mm256_movemask_pd(m0)) | static_cast<unsigned>(_mm256_movemask_pd(m1)) << 4;
}

// Four points (bx, by) rotated by (rc, rs) and moved by (drx, dry): the scalar transform's
// operations, rc·bx − rs·by + drx and rs·bx + rc·by + dry, in its order.
RATCHET_AVX2 inline V4 to_frame_x(V4 rc, V4 rs, V4 drx, V4 bx, V4 by) {
  return _mm256_add_pd(_mm256_sub_pd(_mm256_mul_pd(rc, bx), _mm256_mul_pd(rs, by)), drx);
}
RATCHET_AVX2 inline V4 to_frame_y(V4 rc, V4 rs, V4 dry, V4 bx, V4 by) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(rs, bx), _mm256_mul_pd(rc, by)), dry);
}

// [SECTION] AVX2 clips in registers
//
// After the facing line has cut, the polygon has at most 4 vertices for nine pairs in ten: then it
// is held in one register per coordinate (vertex i in lane i; lanes ≥ n hold copies of vertices),
// and each later clip is a few vector operations — the distances, a movemask for the outside
// vertices, the crossings on every edge (computed before the clip knows which two it needs, so
// that the divisions run beside the bit work that finds them), and the new polygon by one
// table-indexed permutation and two blends. A clip that leaves 5 vertices (three of a
// quadrilateral inside the line: 8 pairs in 100) goes on in two registers per coordinate
// (lanes8_rest). Every value is the scalar clip's, by the same operations in the same order. The
// scalar code's box test (skip a line when the box of what is left lies inside it) is replaced by
// a bound that says when skipping and clipping agree, as in the AVX-512 path; anything else — a
// facing line that leaves more than 4 vertices or does not cut, a vertex within rounding of a
// line, more than one outside run, more than 16 vertices, an area too small to divide by, more than
// one chain — sends the pair to the scalar code.

// Lane permutations of 4 doubles as vpermps indices: row [n][e] sends lane j to vertex (e + j) mod n.
struct Rot4Table {
  alignas(32) std::int32_t v[5][4][8];
  constexpr Rot4Table() : v{} {
    for (int n = 1; n <= 4; ++n)
      for (int e = 0; e < 4; ++e)
        for (int j = 0; j < 4; ++j) {
          v[n][e][2 * j] = 2 * ((e + j) % n);
          v[n][e][2 * j + 1] = 2 * ((e + j) % n) + 1;
        }
  }
};
constexpr Rot4Table kRot4{};

RATCHET_AVX2 inline V4 permute4(V4 v, int n, int e) {
  const __m256i idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(kRot4.v[n][e]));
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), idx));
}

// Lane j set when bit j of m is (m < 16).
RATCHET_AVX2 inline V4 lane_mask(unsigned m) {
  const __m256i bitsv = _mm256_setr_epi64x(1, 2, 4, 8);
  const __m256i mv = _mm256_set1_epi64x(m);
  return _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(mv, bitsv), bitsv));
}

// Of a polygon of 5–8 vertices in two halves (lo: 0–3, hi: 4–7): lanes 1–4 (next_low), and lanes
// 5 … nb−1 then vertex 0 (next_high), so that lane i of the pair holds vertex i+1 mod nb.
RATCHET_AVX2 inline V4 next_low(V4 lo, V4 hi) {
  return _mm256_shuffle_pd(lo, _mm256_permute2f128_pd(lo, hi, 0x21), 0b0101);
}
RATCHET_AVX2 inline V4 next_high(V4 lo, V4 hi, int nb, V4 wrap) {
  return _mm256_blendv_pd(permute4(hi, nb - 4, 1), _mm256_permute4x64_pd(lo, 0), wrap);
}

// The crossing of every edge i → i+1 (ends x, y and xn, yn; distances d and dn; `outside` the
// lanes with d > 0) with the line, stored at xc, yc: t = d / (d − dn), then x + t (xn − x), the
// scalar clip's operations. An edge whose ends are on one side divides by 1 instead: no lane may
// raise a floating-point exception (on a crossing edge |t| ≤ 1).
RATCHET_AVX2 inline void crossings_into(V4 x, V4 y, V4 d, V4 outside, V4 xn, V4 yn, V4 dn, double* xc,
                                        double* yc) {
  const V4 cross = _mm256_xor_pd(outside, _mm256_cmp_pd(dn, _mm256_setzero_pd(), _CMP_GT_OQ));
  const V4 t = _mm256_div_pd(d, _mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_sub_pd(d, dn), cross));
  _mm256_store_pd(xc, _mm256_add_pd(x, _mm256_mul_pd(t, _mm256_sub_pd(xn, x))));
  _mm256_store_pd(yc, _mm256_add_pd(y, _mm256_mul_pd(t, _mm256_sub_pd(yn, y))));
}

struct Lanes4 {
  V4 x, y;
  int n;           // 3 or 4
  unsigned owner;  // bit i: the owner of edge i → i+1
};

// What the vector clips end with: the result is in `out` (kDone), the scalar code must run the pair
// from the start (kScalar: `out` untouched), a clip left more than 4 vertices and lanes8_rest
// goes on from the state in Wide (kWide), or the clips are done and the fan and finish are still
// to run (kOpen: lanes_clips only).
enum class Lanes { kDone, kScalar, kWide, kOpen };

// A clip of a quadrilateral that leaves 5 vertices, for lanes8_rest to take: the polygon before
// it, the crossings on its edges, the entering and leaving edges, and what the clips left need.
struct Wide {
  V4 x, y;
  alignas(32) double xs[4], ys[4];
  unsigned owner;
  int e, l, facing;
  std::uint64_t todo;
  overlap_detail::PairFrame f;
};

// A polygon of 5–8 vertices in two registers per coordinate: vertex i in lane i of (lo, hi). The
// lanes from n on hold finite values (earlier vertices and crossings) that nothing reads as a
// vertex; a crossing computed there divides by a nonzero difference or by 1, so no lane raises a
// floating-point exception.
struct Lanes8 {
  V4 x0, x1, y0, y1;
  int n;           // 5 … 8
  unsigned owner;  // bit i: the owner of edge i → i+1
};

// Lane permutations of 8 doubles in two registers, for n = 5 … 8 and e < n: lane j of the result
// holds vertex (e + j) mod n. Per half of the result: the vpermps indices into either source half,
// and which half each lane takes (all bits set: the high one).
struct Rot8Table {
  alignas(32) std::int32_t idx[9][8][2][8];
  alignas(32) std::int64_t high[9][8][2][4];
  constexpr Rot8Table() : idx{}, high{} {
    for (int n = 5; n <= 8; ++n)
      for (int e = 0; e < n; ++e)
        for (int j = 0; j < 8; ++j) {
          const int src = (e + j) % n, half = j / 4, lane = j % 4;
          idx[n][e][half][2 * lane] = 2 * (src % 4);
          idx[n][e][half][2 * lane + 1] = 2 * (src % 4) + 1;
          high[n][e][half][lane] = src >= 4 ? -1 : 0;
        }
  }
};
constexpr Rot8Table kRot8{};

// Half `half` of an 8-lane polygon of n vertices (lo, hi) rotated so that lane j holds vertex
// (e + j) mod n.
RATCHET_AVX2 inline V4 rotate8(V4 lo, V4 hi, int n, int e, int half) {
  const __m256i idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(kRot8.idx[n][e][half]));
  const V4 sel =
      _mm256_castsi256_pd(_mm256_load_si256(reinterpret_cast<const __m256i*>(kRot8.high[n][e][half])));
  return _mm256_blendv_pd(_mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(lo), idx)),
                          _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(hi), idx)), sel);
}

// The fan columns (w, w (px + qx), w (py + qy)) of the four lanes of one half, transposed: column j
// in lanes 0–2 of c[j] (area_centroid's terms).
RATCHET_AVX2 inline void fan_columns(V4 px, V4 py, V4 qx, V4 qy, V4 c[4]) {
  const V4 zero = _mm256_setzero_pd();
  const V4 w = _mm256_sub_pd(_mm256_mul_pd(px, qy), _mm256_mul_pd(py, qx));
  const V4 wx = _mm256_mul_pd(w, _mm256_add_pd(px, qx)), wy = _mm256_mul_pd(w, _mm256_add_pd(py, qy));
  const V4 t0 = _mm256_unpacklo_pd(w, wx),
           t1 = _mm256_unpackhi_pd(w, wx);  // (w0 wx0 w2 wx2), (w1 wx1 w3 wx3)
  const V4 t2 = _mm256_unpacklo_pd(wy, zero), t3 = _mm256_unpackhi_pd(wy, zero);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

// Area, centroid and, for one chain, normal, tangent and kind, from the fan sums a2, cx, cy (lanes
// 0–2 of `sums`, read from the register: through memory they would put a store forwarding on the
// pair's chain) of the polygon whose vertices are xs, ys and owner bits `owner`; kScalar (with
// `out` untouched) when the scalar finish must decide: not one chain, a chord within the debris
// length, an area too small to divide by.
[[gnu::always_inline]] RATCHET_AVX2 inline Lanes finish_lanes(V4 sums, const double* xs, const double* ys,
                                                              unsigned owner, int n, const ConvexPolygon& a,
                                                              const Pose& pa, const ConvexPolygon& b,
                                                              const overlap_detail::PairFrame& f,
                                                              Overlap& out) {
  const double a2 = _mm256_cvtsd_f64(sums), cx = _mm256_cvtsd_f64(_mm256_permute_pd(sums, 1)),
               cy = _mm_cvtsd_f64(_mm256_extractf128_pd(sums, 1));
  // One chain: the owner changes exactly twice, from the clipper to b at `start`, back at `end`.
  int start, end;
  const bool two = overlap_detail::one_chain_small(owner, n, start, end);
  const double chx = xs[end] - xs[start], chy = ys[end] - ys[start];
  const double tol = f.tol;
  if (!two || !(chx * chx + chy * chy > 16.0 * tol * tol) || !(a2 > 1e-290)) return Lanes::kScalar;
  const double area = 0.5 * a2;
  out.area = std::max(area, 0.0);
  out.centroid = pa.q.apply(Vec2(xs[0] + cx / (3.0 * a2), ys[0] + cy / (3.0 * a2)));
  if (!(area > 0.0)) {
    out.area = 0.0;
    set_normal(out, fallback_normal(-f.dr_world));
    return Lanes::kDone;
  }
  overlap_detail::finish_overlap_one(out, Vec2(xs[start], ys[start]), Vec2(xs[end], ys[end]), a, pa, b,
                                     f.dr_world, f.s, tol);
  return Lanes::kDone;
}

// The clips after the facing line, for a polygon of at most 4 vertices in lanes: kOpen with the
// clipped polygon in p, or how the pair ended.
//
// kWrap: line facing + j may be past a's last; without it a has at most 8 lines, and lane
// facing + j is line facing + j mod na (ConvexPolygon::Lanes).
template <bool kWrap>
[[gnu::always_inline]] RATCHET_AVX2 inline Lanes lanes_clips(Lanes4& p, const ConvexPolygon& a,
                                                             const overlap_detail::PairFrame& f, int facing,
                                                             std::uint64_t todo, Wide& wide, Overlap& out) {
  const int na = a.size();
  const ConvexPolygon::Lanes& al = a.lanes();
  // How far outside a line a vertex must be for the scalar box test to fail for certain.
  const double sure = overlap_detail::sure_outside(f.ra, f.rb);
  const V4 zero = _mm256_setzero_pd(), vsure = _mm256_set1_pd(sure);
  alignas(32) double xs[4], ys[4];
  int n = p.n;
  unsigned all = (1u << n) - 1u;
  while (todo != 0) {
    int k = facing + __builtin_ctzll(todo);
    if constexpr (kWrap) k -= (k >= na) ? na : 0;
    const V4 d = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(al.nx[k]), p.x),
                                             _mm256_mul_pd(_mm256_set1_pd(al.ny[k]), p.y)),
                               _mm256_set1_pd(al.off[k]));
    const V4 outside = _mm256_cmp_pd(d, zero, _CMP_GT_OQ);
    const unsigned om = static_cast<unsigned>(_mm256_movemask_pd(outside)) & all;
    if (om == 0) {  // nothing outside: skipped or uncut, the same
      todo &= todo - 1;
      continue;
    }
    // The crossing on every edge at once, before the clip knows which two it needs, so that the
    // divisions run beside the bit work that finds them.
    crossings_into(p.x, p.y, d, outside, permute4(p.x, n, 1), permute4(p.y, n, 1), permute4(d, n, 1), xs, ys);
    const unsigned far = static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(d, vsure, _CMP_GT_OQ))) & all;
    if (far == 0) return Lanes::kScalar;  // within rounding of the line: the scalar box test decides
    if (om == all) {
      set_normal(out, fallback_normal(-f.dr_world));
      return Lanes::kDone;
    }
    const InsideRun r = overlap_detail::inside_run_small(om, n);
    if (!r.single) return Lanes::kScalar;  // more than one outside run
    const int e = r.enter, l = r.leave, run = r.run;
    todo &= todo - 1;
    if (run + 2 > 4) {  // three vertices of a quadrilateral inside: 5 after the clip
      wide.x = p.x, wide.y = p.y, wide.owner = p.owner, wide.e = e, wide.l = l, wide.todo = todo;
      std::memcpy(wide.xs, xs, sizeof xs), std::memcpy(wide.ys, ys, sizeof ys);
      return Lanes::kWide;
    }
    // Lane 0 the entering crossing (edge e), lanes 1 … run the inside vertices, lane run + 1 the
    // leaving crossing (edge l).
    const V4 first = lane_mask(1u), last = lane_mask(1u << (run + 1));
    p.x = _mm256_blendv_pd(_mm256_blendv_pd(permute4(p.x, n, e), _mm256_broadcast_sd(&xs[e]), first),
                           _mm256_broadcast_sd(&xs[l]), last);
    p.y = _mm256_blendv_pd(_mm256_blendv_pd(permute4(p.y, n, e), _mm256_broadcast_sd(&ys[e]), first),
                           _mm256_broadcast_sd(&ys[l]), last);
    const unsigned rot = ((p.owner >> e) | (p.owner << (n - e))) & all;
    p.owner = (rot & ((1u << (run + 1)) - 1u)) | (1u << (run + 1));
    p.n = n = run + 2;
    all = (1u << n) - 1u;
  }
  return Lanes::kOpen;
}

// Area and centroid by the fan around vertex 0 (area_centroid), the sums in lane order: the
// columns of lanes 0 … n−1 added one after the other; then the finish.
[[gnu::always_inline]] RATCHET_AVX2 inline Lanes lanes_fan(const Lanes4& p, const ConvexPolygon& a,
                                                           const Pose& pa, const ConvexPolygon& b,
                                                           const overlap_detail::PairFrame& f, Overlap& out) {
  const V4 zero = _mm256_setzero_pd();
  alignas(32) double xs[4], ys[4];
  const int n = p.n;
  const V4 vox = _mm256_set1_pd(_mm256_cvtsd_f64(p.x)), voy = _mm256_set1_pd(_mm256_cvtsd_f64(p.y));
  V4 col[4];
  fan_columns(_mm256_sub_pd(p.x, vox), _mm256_sub_pd(p.y, voy), _mm256_sub_pd(permute4(p.x, n, 1), vox),
              _mm256_sub_pd(permute4(p.y, n, 1), voy), col);
  V4 acc = _mm256_add_pd(zero, col[0]);
  acc = _mm256_add_pd(acc, col[1]);
  acc = _mm256_add_pd(acc, col[2]);
  if (n == 4) acc = _mm256_add_pd(acc, col[3]);
  _mm256_store_pd(xs, p.x), _mm256_store_pd(ys, p.y);
  return finish_lanes(acc, xs, ys, p.owner, n, a, pa, b, f, out);
}

// The clips after the facing line and the finish, for a polygon of at most 4 vertices in lanes.
[[gnu::always_inline]] RATCHET_AVX2 inline Lanes lanes_rest(Lanes4 p, const ConvexPolygon& a, const Pose& pa,
                                                            const ConvexPolygon& b,
                                                            const overlap_detail::PairFrame& f, int facing,
                                                            std::uint64_t todo, Wide& wide, Overlap& out) {
  const Lanes r = lanes_clips<true>(p, a, f, facing, todo, wide, out);
  return r == Lanes::kOpen ? lanes_fan(p, a, pa, b, f, out) : r;
}

RATCHET_AVX2 bool lanes8_rest(const Wide& w, const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                              Overlap& out);

// The clips left (the lines in `todo`, from `facing` on) and the finish for a polygon of 5–8
// vertices in two registers per coordinate (lanes_rest's clips, value for value). A clip that
// leaves 4 or fewer goes back to lanes_rest. False, with `out` untouched, when the scalar code must
// decide.
[[gnu::always_inline]] RATCHET_AVX2 inline bool lanes8_clips(Lanes8 p, std::uint64_t todo, int facing,
                                                             const overlap_detail::PairFrame& f,
                                                             const ConvexPolygon& a, const Pose& pa,
                                                             const ConvexPolygon& b, Overlap& out) {
  const int na = a.size();
  const ConvexPolygon::Lanes& al = a.lanes();
  const double sure = overlap_detail::sure_outside(f.ra, f.rb);
  const V4 zero = _mm256_setzero_pd(), vsure = _mm256_set1_pd(sure);
  alignas(32) double xs[8], ys[8];
  while (todo != 0) {
    int k = facing + __builtin_ctzll(todo);
    k -= (k >= na) ? na : 0;
    const int n = p.n;
    const unsigned all = (1u << n) - 1u;
    const V4 nx = _mm256_set1_pd(al.nx[k]), ny = _mm256_set1_pd(al.ny[k]), c = _mm256_set1_pd(al.off[k]);
    const V4 d0 = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, p.x0), _mm256_mul_pd(ny, p.y0)), c);
    const V4 d1 = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, p.x1), _mm256_mul_pd(ny, p.y1)), c);
    const V4 out0 = _mm256_cmp_pd(d0, zero, _CMP_GT_OQ), out1 = _mm256_cmp_pd(d1, zero, _CMP_GT_OQ);
    const unsigned om = bits(out0, out1) & all;
    if (om == 0) {
      todo &= todo - 1;
      continue;
    }
    const V4 wrap = lane_mask(1u << (n - 5));
    crossings_into(p.x0, p.y0, d0, out0, next_low(p.x0, p.x1), next_low(p.y0, p.y1), next_low(d0, d1), xs,
                   ys);
    crossings_into(p.x1, p.y1, d1, out1, next_high(p.x0, p.x1, n, wrap), next_high(p.y0, p.y1, n, wrap),
                   next_high(d0, d1, n, wrap), xs + 4, ys + 4);
    const unsigned far =
        bits(_mm256_cmp_pd(d0, vsure, _CMP_GT_OQ), _mm256_cmp_pd(d1, vsure, _CMP_GT_OQ)) & all;
    if (far == 0) return false;
    if (om == all) {
      set_normal(out, fallback_normal(-f.dr_world));
      return true;
    }
    const InsideRun r = overlap_detail::inside_run_small(om, n);
    if (!r.single) return false;
    const int e = r.enter, l = r.leave, run = r.run;
    if (run + 2 > 8) return false;  // more than 8 vertices
    todo &= todo - 1;
    const int li = run + 1;  // the lane of the leaving crossing
    const V4 first = lane_mask(1u);
    if (run + 2 <= 4) {  // back to one register: lane 0 the entering crossing, then as below
      Lanes4 q;
      const V4 last = lane_mask(1u << li);
      q.x =
          _mm256_blendv_pd(_mm256_blendv_pd(rotate8(p.x0, p.x1, n, e, 0), _mm256_broadcast_sd(&xs[e]), first),
                           _mm256_broadcast_sd(&xs[l]), last);
      q.y =
          _mm256_blendv_pd(_mm256_blendv_pd(rotate8(p.y0, p.y1, n, e, 0), _mm256_broadcast_sd(&ys[e]), first),
                           _mm256_broadcast_sd(&ys[l]), last);
      const unsigned rot = ((p.owner >> e) | (p.owner << (n - e))) & all;
      q.owner = (rot & ((1u << li) - 1u)) | (1u << li);
      q.n = run + 2;
      Wide wide;
      const Lanes done = lanes_rest(q, a, pa, b, f, facing, todo, wide, out);
      if (done != Lanes::kWide) return done == Lanes::kDone;
      wide.facing = facing, wide.f = f;
      return lanes8_rest(wide, a, pa, b, out);
    }
    const V4 last0 = lane_mask(li < 4 ? 1u << li : 0u), last1 = lane_mask(li >= 4 ? 1u << (li - 4) : 0u);
    const V4 xe = _mm256_broadcast_sd(&xs[e]), ye = _mm256_broadcast_sd(&ys[e]);
    const V4 xl = _mm256_broadcast_sd(&xs[l]), yl = _mm256_broadcast_sd(&ys[l]);
    const V4 x0 = rotate8(p.x0, p.x1, n, e, 0), x1 = rotate8(p.x0, p.x1, n, e, 1);
    const V4 y0 = rotate8(p.y0, p.y1, n, e, 0), y1 = rotate8(p.y0, p.y1, n, e, 1);
    p.x0 = _mm256_blendv_pd(_mm256_blendv_pd(x0, xe, first), xl, last0);
    p.y0 = _mm256_blendv_pd(_mm256_blendv_pd(y0, ye, first), yl, last0);
    p.x1 = _mm256_blendv_pd(x1, xl, last1);
    p.y1 = _mm256_blendv_pd(y1, yl, last1);
    const unsigned rot = ((p.owner >> e) | (p.owner << (n - e))) & all;
    p.owner = (rot & ((1u << li) - 1u)) | (1u << li);
    p.n = run + 2;
  }

  // Area and centroid by the fan around vertex 0, the columns of lanes 0 … n−1 in order.
  const int n = p.n;
  const V4 vox = _mm256_set1_pd(_mm256_cvtsd_f64(p.x0)), voy = _mm256_set1_pd(_mm256_cvtsd_f64(p.y0));
  const V4 wrap = lane_mask(1u << (n - 5));
  V4 lo[4], hi[4];
  fan_columns(_mm256_sub_pd(p.x0, vox), _mm256_sub_pd(p.y0, voy), _mm256_sub_pd(next_low(p.x0, p.x1), vox),
              _mm256_sub_pd(next_low(p.y0, p.y1), voy), lo);
  fan_columns(_mm256_sub_pd(p.x1, vox), _mm256_sub_pd(p.y1, voy),
              _mm256_sub_pd(next_high(p.x0, p.x1, n, wrap), vox),
              _mm256_sub_pd(next_high(p.y0, p.y1, n, wrap), voy), hi);
  V4 acc = _mm256_add_pd(zero, lo[0]);
  for (int j = 1; j < 4; ++j) acc = _mm256_add_pd(acc, lo[j]);
  for (int j = 0; j < n - 4; ++j) acc = _mm256_add_pd(acc, hi[j]);
  _mm256_store_pd(xs, p.x0), _mm256_store_pd(xs + 4, p.x1);
  _mm256_store_pd(ys, p.y0), _mm256_store_pd(ys + 4, p.y1);
  return finish_lanes(acc, xs, ys, p.owner, n, a, pa, b, f, out) == Lanes::kDone;
}

// The clips left and the finish after a clip of a quadrilateral that left 5 vertices (lanes_rest's,
// on two registers per coordinate). Called once lanes_rest has returned, so that its registers are
// not spilled around a call on the common path. False, with `out` untouched, when the scalar code
// must decide.
[[gnu::noinline]] RATCHET_AVX2 bool lanes8_rest(const Wide& w, const ConvexPolygon& a, const Pose& pa,
                                                const ConvexPolygon& b, Overlap& out) {
  // The clip that left three vertices (run = 3): lane 0 the entering crossing, lanes 1–3 the inside
  // vertices, lane 4 the leaving crossing.
  Lanes8 p;
  const int e = w.e, l = w.l;
  const V4 first = lane_mask(1u);
  p.x0 = _mm256_blendv_pd(permute4(w.x, 4, e), _mm256_broadcast_sd(&w.xs[e]), first);
  p.y0 = _mm256_blendv_pd(permute4(w.y, 4, e), _mm256_broadcast_sd(&w.ys[e]), first);
  p.x1 = _mm256_broadcast_sd(&w.xs[l]), p.y1 = _mm256_broadcast_sd(&w.ys[l]);
  p.owner = (((w.owner >> e) | (w.owner << (4 - e))) & 15u) | 16u;
  p.n = 5;
  return lanes8_clips(p, w.todo, w.facing, w.f, a, pa, b, out);
}

// A pair on lanes_pair's path, between its stages: lanes_pair runs them one after the other,
// overlap_two_avx2_small for two pairs in turn, so that each pair's chain of dependent operations
// (the facing line, then the clip by it, then the next clip) runs beside the other's.
struct PairLanes {
  const ConvexPolygon* a;
  const Pose* pa;
  const ConvexPolygon* b;
  const Pose* pb;
  overlap_detail::PairFrame f;
  int facing;
  std::uint64_t todo;  // the lines left, bit 0 the facing line
  unsigned om;         // b's vertices outside the facing line
  bool go;             // still on the path: the next stage runs
  Lanes st;            // how the pair ended when go is false
  Lanes4 p;            // after the facing clip: the polygon in lanes
  // b in a's frame, and the crossings of its edges i → i+1 with the facing line.
  alignas(32) double bx[8], by[8], fxc[8], fyc[8];
};

// Stage 1: the frame, the facing line (the first largest n_k·dr) and the lines b's bounding circle
// reaches.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_frame(PairLanes& S, Overlap& out) {
  const ConvexPolygon& a = *S.a;
  const int na = a.size();
  overlap_detail::PairFrame& f = S.f;
  S.go = false;
  if (!overlap_detail::frame_pair(a, *S.pa, *S.b, *S.pb, f)) {
    set_normal(out, fallback_normal(-f.dr_world));
    S.st = Lanes::kDone;
    return;
  }
  S.st = Lanes::kScalar;
  // A frame that is not finite: the scalar loop's order decides (n·dr could be NaN, and the
  // largest of it undefined). One test of both coordinates: NaN fails it, and so does infinity.
  if (!(std::abs(f.drx) + std::abs(f.dry) <= std::numeric_limits<double>::max())) return;
  const ConvexPolygon::Lanes& al = a.lanes();
  int facing;
  unsigned reach_mask;
  const unsigned valid = (1u << na) - 1u;
  {
    // Lanes from na on repeat a's lines (ConvexPolygon::Lanes): the largest over the two
    // registers is the largest over the lines, and its first lane is the line it repeats.
    const V4 nx0 = _mm256_load_pd(al.nx), ny0 = _mm256_load_pd(al.ny);
    const V4 nx1 = _mm256_load_pd(al.nx + 4), ny1 = _mm256_load_pd(al.ny + 4);
    const V4 off0 = _mm256_load_pd(al.off), off1 = _mm256_load_pd(al.off + 4);
    const V4 drx = _mm256_set1_pd(f.drx), dry = _mm256_set1_pd(f.dry);
    const V4 v0 = _mm256_add_pd(_mm256_mul_pd(nx0, drx), _mm256_mul_pd(ny0, dry));
    const V4 v1 = _mm256_add_pd(_mm256_mul_pd(nx1, drx), _mm256_mul_pd(ny1, dry));
    V4 m = _mm256_max_pd(v0, v1);
    m = _mm256_max_pd(m, _mm256_permute2f128_pd(m, m, 1));
    m = _mm256_max_pd(m, _mm256_permute_pd(m, 0b0101));  // the largest in every lane
    facing = __builtin_ctz(bits(_mm256_cmp_pd(v0, m, _CMP_EQ_OQ), _mm256_cmp_pd(v1, m, _CMP_EQ_OQ)));
    const V4 minus_rb = _mm256_set1_pd(-f.rb);
    reach_mask = bits(_mm256_cmp_pd(_mm256_sub_pd(v0, off0), minus_rb, _CMP_GT_OQ),
                      _mm256_cmp_pd(_mm256_sub_pd(v1, off1), minus_rb, _CMP_GT_OQ)) &
                 valid;
  }
  // The reaching lines in the order facing, facing + 1, …; the facing line must cut first.
  // rotate_lines for na ≤ 8, by a shift of the mask written out twice.
  const std::uint64_t todo = ((reach_mask | (reach_mask << na)) >> facing) & valid;
  if ((todo & 1) == 0) return;
  S.facing = facing, S.todo = todo, S.go = true;
}

// Stage 2: b in a's body frame, its distances from the facing line (clip_line's) and the crossing
// on every edge i → i+1 with it (lanes_rest's), so that the first clip only picks two and its
// divisions run beside the bit work that finds them.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_facing(PairLanes& S) {
  const ConvexPolygon::Lanes& al = S.a->lanes();
  const ConvexPolygon::Lanes& bl = S.b->lanes();
  const int nb = S.b->size();
  const overlap_detail::PairFrame& f = S.f;
  const V4 bx0 = _mm256_load_pd(bl.vx), by0 = _mm256_load_pd(bl.vy);
  const V4 bx1 = _mm256_load_pd(bl.vx + 4), by1 = _mm256_load_pd(bl.vy + 4);
  const V4 rc = _mm256_set1_pd(f.rel.c), rs = _mm256_set1_pd(f.rel.s);
  const V4 drx = _mm256_set1_pd(f.drx), dry = _mm256_set1_pd(f.dry);
  const V4 x0 = to_frame_x(rc, rs, drx, bx0, by0), y0 = to_frame_y(rc, rs, dry, bx0, by0);
  const V4 x1 = to_frame_x(rc, rs, drx, bx1, by1), y1 = to_frame_y(rc, rs, dry, bx1, by1);
  _mm256_store_pd(S.bx, x0), _mm256_store_pd(S.by, y0);
  _mm256_store_pd(S.bx + 4, x1), _mm256_store_pd(S.by + 4, y1);
  const V4 nx = _mm256_set1_pd(al.nx[S.facing]), ny = _mm256_set1_pd(al.ny[S.facing]);
  const V4 c = _mm256_set1_pd(al.off[S.facing]);
  const V4 d0 = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, x0), _mm256_mul_pd(ny, y0)), c);
  const V4 d1 = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, x1), _mm256_mul_pd(ny, y1)), c);
  const V4 zero = _mm256_setzero_pd();
  const V4 out0 = _mm256_cmp_pd(d0, zero, _CMP_GT_OQ), out1 = _mm256_cmp_pd(d1, zero, _CMP_GT_OQ);
  S.om = bits(out0, out1) & ((1u << nb) - 1u);
  // Lane i+1 of vertex i is the next lane, and vertex 0 for i = nb−1.
  V4 xn0, yn0, dn0, xn1 = x1, yn1 = y1, dn1 = d1;
  if (nb <= 4) {
    xn0 = permute4(x0, nb, 1), yn0 = permute4(y0, nb, 1), dn0 = permute4(d0, nb, 1);
  } else {
    xn0 = next_low(x0, x1), yn0 = next_low(y0, y1), dn0 = next_low(d0, d1);
    const V4 wrap = lane_mask(1u << (nb - 5));
    xn1 = next_high(x0, x1, nb, wrap), yn1 = next_high(y0, y1, nb, wrap), dn1 = next_high(d0, d1, nb, wrap);
  }
  crossings_into(x0, y0, d0, out0, xn0, yn0, dn0, S.fxc, S.fyc);
  if (nb > 4) crossings_into(x1, y1, d1, out1, xn1, yn1, dn1, S.fxc + 4, S.fyc + 4);
}

// Stage 3: the facing line's clip (clip_known's fast path, value for value), when it leaves at
// most 4 vertices: b's edges, then the clipper's from the leaving crossing.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_first_clip(PairLanes& S) {
  const int nb = S.b->size();
  const unsigned om = S.om, all = (1u << nb) - 1u;
  S.go = false;
  if (om == 0 || om == all) return;
  const InsideRun r = overlap_detail::inside_run_small(om, nb);
  const int e = r.enter, l = r.leave, run = r.run;
  if (!r.single || run > 2) return;
  S.todo &= S.todo - 1;
  const int e1 = e + 1 == nb ? 0 : e + 1;
  const double xi = S.fxc[e], yi = S.fyc[e], xo = S.fxc[l], yo = S.fyc[l];
  if (run == 1) {  // e+1 = l
    S.p.x = _mm256_setr_pd(xi, S.bx[e1], xo, xi);
    S.p.y = _mm256_setr_pd(yi, S.by[e1], yo, yi);
  } else {
    const int e2 = e1 + 1 == nb ? 0 : e1 + 1;  // = l
    S.p.x = _mm256_setr_pd(xi, S.bx[e1], S.bx[e2], xo);
    S.p.y = _mm256_setr_pd(yi, S.by[e1], S.by[e2], yo);
  }
  S.p.n = run + 2;
  S.p.owner = 1u << (run + 1);
  S.go = true;
}

// Stage 4: the clips left (lanes_clips), then S.st says how they ended.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_later_clips(PairLanes& S, Wide& wide, Overlap& out) {
  S.st = lanes_clips<false>(S.p, *S.a, S.f, S.facing, S.todo, wide, out);
}

// The rest of a pair after stage 4 (or after a stage that left the path): the fan and finish, the
// clips in two registers a coordinate, or the wider path and the scalar code.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_complete(PairLanes& S, Wide& wide, Overlap& out) {
  Lanes r = S.st;
  if (r == Lanes::kOpen) r = lanes_fan(S.p, *S.a, *S.pa, *S.b, S.f, out);
  if (r == Lanes::kDone) return;
  if (r == Lanes::kWide) {
    wide.facing = S.facing, wide.f = S.f;
    if (lanes8_rest(wide, *S.a, *S.pa, *S.b, out)) return;
  } else if (overlap_detail::overlap_avx2_wide(*S.a, *S.pa, *S.b, *S.pb, out)) {
    // Off lanes_pair's path (a facing clip that keeps 3–6 of b's vertices, among others): the
    // prologue again from memory, which takes those to two registers a coordinate.
    return;
  }
  overlap_scalar_into(*S.a, *S.pa, *S.b, *S.pb, out);  // `out` is still the default Overlap
}

// The whole pair in registers, on the scalar code's common path: the stages in turn.
[[gnu::always_inline]] RATCHET_AVX2 inline void lanes_pair(const ConvexPolygon& a, const Pose& pa,
                                                           const ConvexPolygon& b, const Pose& pb,
                                                           Overlap& out) {
  PairLanes S;
  S.a = &a, S.pa = &pa, S.b = &b, S.pb = &pb;
  Wide wide;
  lanes_frame(S, out);
  if (S.go) lanes_facing(S);
  if (S.go) lanes_first_clip(S);
  if (S.go) lanes_later_clips(S, wide, out);
  lanes_complete(S, wide, out);
}

// lanes_pair for a pair with a polygon of 9–16 vertices (in bench step's sample, 6 grains of 9 and
// 10 vertices, in 4 % of the calls), and for the pairs lanes_pair turns down: the same values by
// the same operations, over four registers a coordinate, with the next vertex of each lane read
// back from memory, and a facing clip that leaves 5–8 vertices taken on in two registers. Out of
// the common path it is called, not inlined, so that lanes_pair's register allocation stays its own.
[[gnu::noinline]] RATCHET_AVX2 Lanes lanes_pair16(const ConvexPolygon& a, const Pose& pa,
                                                  const ConvexPolygon& b, const Pose& pb, Wide& wide,
                                                  Overlap& out) {
  using overlap_detail::PairFrame;
  const int na = a.size(), nb = b.size();
  PairFrame f;
  if (!overlap_detail::frame_pair(a, pa, b, pb, f)) {
    set_normal(out, fallback_normal(-f.dr_world));
    return Lanes::kDone;
  }

  // The facing line (the first largest n_k·dr) and the lines b's bounding circle reaches.
  const ConvexPolygon::Lanes& al = a.lanes();
  const unsigned valid = (1u << na) - 1u;
  int facing;
  std::uint64_t reach_mask = 0;
  {
    const V4 drx = _mm256_set1_pd(f.drx), dry = _mm256_set1_pd(f.dry), minus_rb = _mm256_set1_pd(-f.rb);
    const V4 lowest = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    V4 w[4];
    unsigned nan = 0;
    for (int c = 0; c < 4; ++c) {
      const V4 v = _mm256_add_pd(_mm256_mul_pd(_mm256_load_pd(al.nx + 4 * c), drx),
                                 _mm256_mul_pd(_mm256_load_pd(al.ny + 4 * c), dry));
      nan |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(v, v, _CMP_UNORD_Q))) << (4 * c);
      w[c] = _mm256_blendv_pd(lowest, v, lane_mask((valid >> (4 * c)) & 15u));
      reach_mask |= static_cast<std::uint64_t>(_mm256_movemask_pd(_mm256_cmp_pd(
                        _mm256_sub_pd(v, _mm256_load_pd(al.off + 4 * c)), minus_rb, _CMP_GT_OQ)))
                    << (4 * c);
    }
    if ((nan & valid) != 0) return Lanes::kScalar;  // a NaN: the scalar loop's order decides
    V4 m = _mm256_max_pd(_mm256_max_pd(w[0], w[1]), _mm256_max_pd(w[2], w[3]));
    m = _mm256_max_pd(m, _mm256_permute2f128_pd(m, m, 1));
    m = _mm256_max_pd(m, _mm256_permute_pd(m, 0b0101));  // the largest in every lane
    unsigned at = 0;
    for (int c = 0; c < 4; ++c)
      at |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(w[c], m, _CMP_EQ_OQ))) << (4 * c);
    facing = __builtin_ctz(at & valid);
    reach_mask &= valid;
  }
  std::uint64_t todo = overlap_detail::rotate_lines(reach_mask, facing, na);
  if ((todo & 1) == 0) return Lanes::kScalar;

  // b in a's frame and its distances from the facing line, all 16 lanes (those from nb on are
  // b's zero lanes moved into the frame: finite), vertex 0 again after the last one and in the
  // spare lanes, so that an unaligned load at i + 1 gives each lane's next vertex.
  alignas(32) double bx[20], by[20], bd[20], fxc[16], fyc[16];
  unsigned om = 0;
  {
    const ConvexPolygon::Lanes& bl = b.lanes();
    const V4 rc = _mm256_set1_pd(f.rel.c), rs = _mm256_set1_pd(f.rel.s);
    const V4 drx = _mm256_set1_pd(f.drx), dry = _mm256_set1_pd(f.dry);
    const V4 nx = _mm256_set1_pd(al.nx[facing]), ny = _mm256_set1_pd(al.ny[facing]);
    const V4 c = _mm256_set1_pd(al.off[facing]), zero = _mm256_setzero_pd();
    for (int k = 0; k < 16; k += 4) {
      const V4 x = to_frame_x(rc, rs, drx, _mm256_load_pd(bl.vx + k), _mm256_load_pd(bl.vy + k));
      const V4 y = to_frame_y(rc, rs, dry, _mm256_load_pd(bl.vx + k), _mm256_load_pd(bl.vy + k));
      const V4 d = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, x), _mm256_mul_pd(ny, y)), c);
      _mm256_store_pd(bx + k, x), _mm256_store_pd(by + k, y), _mm256_store_pd(bd + k, d);
      om |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(d, zero, _CMP_GT_OQ))) << k;
    }
    om &= (1u << nb) - 1u;
    for (int k = nb; k < 20; ++k) bx[k] = bx[0], by[k] = by[0], bd[k] = bd[0];
    for (int k = 0; k < nb; k += 4) {
      const V4 d = _mm256_load_pd(bd + k);
      crossings_into(_mm256_load_pd(bx + k), _mm256_load_pd(by + k), d, _mm256_cmp_pd(d, zero, _CMP_GT_OQ),
                     _mm256_loadu_pd(bx + k + 1), _mm256_loadu_pd(by + k + 1), _mm256_loadu_pd(bd + k + 1),
                     fxc + k, fyc + k);
    }
  }
  // The facing line's clip and the rest, as lanes_pair ends. A copy: as one inline function shared
  // by the two, lanes_pair took 16 instructions a pair more (callgrind, the benchmark's pairs).
  const unsigned all = (1u << nb) - 1u;
  if (om == 0 || om == all) return Lanes::kScalar;
  const InsideRun r = overlap_detail::inside_run(om, nb);
  const int e = r.enter, l = r.leave, run = r.run;
  if (!r.single || run + 2 > 8) return Lanes::kScalar;
  todo &= todo - 1;
  if (run > 2) {  // 5–8 vertices after the facing clip: two registers a coordinate
    alignas(32) double px[8], py[8];
    px[0] = fxc[e], py[0] = fyc[e];
    for (int j = 1; j <= run; ++j) {
      const int v = (e + j) % nb;
      px[j] = bx[v], py[j] = by[v];
    }
    for (int j = run + 1; j < 8; ++j) px[j] = fxc[l], py[j] = fyc[l];
    Lanes8 p;
    p.x0 = _mm256_load_pd(px), p.x1 = _mm256_load_pd(px + 4);
    p.y0 = _mm256_load_pd(py), p.y1 = _mm256_load_pd(py + 4);
    p.owner = 1u << (run + 1);
    p.n = run + 2;
    return lanes8_clips(p, todo, facing, f, a, pa, b, out) ? Lanes::kDone : Lanes::kScalar;
  }
  const int e1 = e + 1 == nb ? 0 : e + 1;
  const double xi = fxc[e], yi = fyc[e], xo = fxc[l], yo = fyc[l];
  Lanes4 p;
  if (run == 1) {  // e+1 = l
    p.x = _mm256_setr_pd(xi, bx[e1], xo, xi);
    p.y = _mm256_setr_pd(yi, by[e1], yo, yi);
  } else {
    const int e2 = e1 + 1 == nb ? 0 : e1 + 1;  // = l
    p.x = _mm256_setr_pd(xi, bx[e1], bx[e2], xo);
    p.y = _mm256_setr_pd(yi, by[e1], by[e2], yo);
  }
  p.n = run + 2;
  p.owner = 1u << (run + 1);
  const Lanes done = lanes_rest(p, a, pa, b, f, facing, todo, wide, out);
  if (done == Lanes::kWide) wide.facing = facing, wide.f = f;
  return done;
}

}  // namespace

namespace overlap_detail {

// The pair in lanes, or through the scalar code; `out` is a default Overlap.
[[gnu::always_inline]] RATCHET_AVX2 inline void avx2_small_into(const ConvexPolygon& a, const Pose& pa,
                                                                const ConvexPolygon& b, const Pose& pb,
                                                                Overlap& out) {
  lanes_pair(a, pa, b, pb, out);
}

RATCHET_AVX2 bool overlap_avx2_wide(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                                    const Pose& pb, Overlap& out) {
  Wide wide;
  const Lanes r = lanes_pair16(a, pa, b, pb, wide, out);
  return r == Lanes::kDone || (r == Lanes::kWide && lanes8_rest(wide, a, pa, b, out));
}

RATCHET_AVX2 void overlap_avx2(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                               Overlap& out) {
  if (a.size() <= 8 && b.size() <= 8) {
    avx2_small_into(a, pa, b, pb, out);
    return;
  }
  if (a.size() <= 16 && b.size() <= 16 && overlap_avx2_wide(a, pa, b, pb, out)) return;
  overlap_scalar_into(a, pa, b, pb, out);  // `out` is still the default Overlap
}

RATCHET_AVX2 Overlap overlap_avx2_small(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                                        const Pose& pb) {
  Overlap out;
  avx2_small_into(a, pa, b, pb, out);
  return out;
}

// lanes_pair's stages for two pairs: the frames and the facing lines' distances of both, then
// pair 0's clips and pair 1's, then the two completions in a loop. (Out of tree, on the benchmark's
// pairs: this order took 2-3 % less time than the facing clips of both before the later clips of
// either; the completions inlined once each instead of the loop, 4-8 % more.)
RATCHET_AVX2 void overlap_two_avx2_small(const ConvexPolygon& a0, const Pose& pa0, const ConvexPolygon& b0,
                                         const Pose& pb0, const ConvexPolygon& a1, const Pose& pa1,
                                         const ConvexPolygon& b1, const Pose& pb1, Overlap& out0,
                                         Overlap& out1) {
  PairLanes S0, S1;
  S0.a = &a0, S0.pa = &pa0, S0.b = &b0, S0.pb = &pb0;
  S1.a = &a1, S1.pa = &pa1, S1.b = &b1, S1.pb = &pb1;
  Wide wide0, wide1;
  lanes_frame(S0, out0);
  lanes_frame(S1, out1);
  if (S0.go) lanes_facing(S0);
  if (S1.go) lanes_facing(S1);
  if (S0.go) lanes_first_clip(S0);
  if (S0.go) lanes_later_clips(S0, wide0, out0);
  if (S1.go) lanes_first_clip(S1);
  if (S1.go) lanes_later_clips(S1, wide1, out1);
  PairLanes* S[2] = {&S0, &S1};
  Wide* W[2] = {&wide0, &wide1};
  Overlap* O[2] = {&out0, &out1};
#pragma GCC unroll 1
  for (int k = 0; k < 2; ++k) lanes_complete(*S[k], *W[k], *O[k]);
}

}  // namespace overlap_detail

#else

namespace overlap_detail {
void overlap_avx2(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb,
                  Overlap& out) {
  overlap_scalar_into(a, pa, b, pb, out);
}
bool overlap_avx2_wide(const ConvexPolygon&, const Pose&, const ConvexPolygon&, const Pose&, Overlap&) {
  return false;
}
Overlap overlap_avx2_small(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  Overlap out;
  overlap_scalar_into(a, pa, b, pb, out);
  return out;
}
void overlap_two_avx2_small(const ConvexPolygon& a0, const Pose& pa0, const ConvexPolygon& b0,
                            const Pose& pb0, const ConvexPolygon& a1, const Pose& pa1,
                            const ConvexPolygon& b1, const Pose& pb1, Overlap& out0, Overlap& out1) {
  overlap_scalar_into(a0, pa0, b0, pb0, out0);
  overlap_scalar_into(a1, pa1, b1, pb1, out1);
}
}  // namespace overlap_detail

#endif

// [SECTION] Separation bound

namespace {

// How far b lies beyond a's facing line, in a's body frame: min over b's vertices v of
// n·(R v + dr) − c = (R⁻¹ n)·v + (n·dr − c). Negative or zero when the line does not separate.
double facing_clearance(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  const Vec2 dr = pa.q.apply_inv(pb.r - pa.r);
  const Rot rel = pa.q.relative(pb.q);
  const Vec2* an = a.normals().data();
  int k = 0;
  double best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < a.size(); ++i) {
    const double v = an[i].x() * dr.x() + an[i].y() * dr.y();
    k = v > best ? i : k;
    best = std::max(best, v);
  }
  const Vec2 nb = rel.apply_inv(an[k]);
  const double base = an[k].x() * dr.x() + an[k].y() * dr.y() - a.offsets()[k];
  double m = std::numeric_limits<double>::infinity();
  for (const Vec2& v : b.vertices()) m = std::min(m, nb.x() * v.x() + nb.y() * v.y());
  return m + base;
}

}  // namespace

double separation_bound(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  const double g = std::max(facing_clearance(a, pa, b, pb), facing_clearance(b, pb, a, pa));
  // Each clearance is within ~10 u (r_a + r_b + |dr|) of the exact one (u the unit roundoff: the
  // transform, the rotated normal, two dot products); the margin is far above that.
  const Vec2 dr = pb.r - pa.r;
  const double margin =
      1e-12 * (a.bounding_radius() + b.bounding_radius() + std::abs(dr.x()) + std::abs(dr.y()));
  return g > margin ? g - margin : 0.0;  // also 0 for NaN
}

// [SECTION] Polygon–half-plane

namespace {

// The solid {x : n·x ≤ h} in a's body frame, and a's bounding radius. Sets out's normal (the wall
// normal); false when a's bounding circle is clear of the wall.
struct WallFrame {
  Vec2 n;
  double h, ra;
};
bool wall_frame(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall, WallFrame& f, Overlap& out) {
  set_normal(out, wall.normal);
  f.n = pa.q.apply_inv(wall.normal);
  f.h = wall.offset - wall.normal.dot(pa.r);
  f.ra = a.bounding_radius();
  return !(f.h <= -f.ra);
}

// The chain, the wall line inside the grain, from p to q (a's frame): counter-clockwise around the
// overlap, so that R₋₉₀(end − start) is the wall normal, as for grain pairs. Set when longer than
// the debris length tol.
void wall_chain(Overlap& out, const Pose& pa, const Vec2& p, const Vec2& q, double tol) {
  if (!((q - p).squaredNorm() > tol * tol)) return;
  out.chains[0] = {pa.q.apply(p), pa.q.apply(q)};
  out.chain_count = 1;
  out.crossings = 2;
}

void wall_kind(const ConvexPolygon& a, double ra, Overlap& out) {
  if (out.area <= OverlapTolerance::kArea * ra * ra)
    out.kind = OverlapKind::kTouching;
  else if (out.chain_count == 0 || out.area >= OverlapTolerance::kContainment * a.area())
    out.kind = OverlapKind::kContainment;
  else
    out.kind = OverlapKind::kContact;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

// The common path below in AVX2 registers, for a grain of at most 8 vertices of which one or two
// lie in the solid (the overlap a triangle or a quadrilateral): the distances of all vertices at
// once, the run from the table, the overlap in one register per coordinate and its fan sums lane by
// lane (area_centroid's terms in its order), every value by the scalar path's operations: bitwise
// its result (tested). True when it has the result in `out`; false, with `out` as wall_frame left
// it, for every other case, which the scalar code then takes. In `bench step` it took every call
// that got past the bounding circle's test; out of tree, on grains resting up to 2 % of their
// radius in a wall, 13–24 % less time a call than the scalar path, whose three loops over the
// vertices each end in a branch the predictor misses.
RATCHET_AVX2 bool wall_lanes(const ConvexPolygon& a, const Pose& pa, const WallFrame& f, Overlap& out) {
  const int na = a.size();
  const ConvexPolygon::Lanes& al = a.lanes();
  const V4 nx = _mm256_set1_pd(f.n.x()), ny = _mm256_set1_pd(f.n.y()), h = _mm256_set1_pd(f.h);
  const V4 d0 = _mm256_sub_pd(
      _mm256_add_pd(_mm256_mul_pd(nx, _mm256_load_pd(al.vx)), _mm256_mul_pd(ny, _mm256_load_pd(al.vy))), h);
  const V4 d1 = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(nx, _mm256_load_pd(al.vx + 4)),
                                            _mm256_mul_pd(ny, _mm256_load_pd(al.vy + 4))),
                              h);
  const V4 zero = _mm256_setzero_pd();
  const unsigned all = (1u << na) - 1u;
  const unsigned om = bits(_mm256_cmp_pd(d0, zero, _CMP_GT_OQ), _mm256_cmp_pd(d1, zero, _CMP_GT_OQ)) & all;
  if (om == all) return true;  // clear of the solid
  if (om == 0) return false;   // wholly in it: the general path
  const InsideRun r = overlap_detail::inside_run_small(om, na);
  if (!r.single || r.run > 2) return false;
  alignas(32) double d[8];
  _mm256_store_pd(d, d0), _mm256_store_pd(d + 4, d1);
  const double* vx = al.vx;
  const double* vy = al.vy;
  const int e = r.enter, e1 = e + 1 == na ? 0 : e + 1, l = r.leave, l1 = l + 1 == na ? 0 : l + 1;
  const double ti = d[e] / (d[e] - d[e1]);
  const double xi = vx[e] + ti * (vx[e1] - vx[e]), yi = vy[e] + ti * (vy[e1] - vy[e]);
  const double to = d[l] / (d[l] - d[l1]);
  const double xo = vx[l] + to * (vx[l1] - vx[l]), yo = vy[l] + to * (vy[l1] - vy[l]);
  // The entering crossing, the run, the leaving crossing (lane 3 a copy of lane 0 for a triangle).
  V4 px, py;
  const int n = r.run + 2;
  if (r.run == 1) {
    px = _mm256_setr_pd(xi, vx[e1], xo, xi);
    py = _mm256_setr_pd(yi, vy[e1], yo, yi);
  } else {
    px = _mm256_setr_pd(xi, vx[e1], vx[l], xo);
    py = _mm256_setr_pd(yi, vy[e1], vy[l], yo);
  }
  const V4 vox = _mm256_set1_pd(xi), voy = _mm256_set1_pd(yi);
  V4 col[4];
  fan_columns(_mm256_sub_pd(px, vox), _mm256_sub_pd(py, voy), _mm256_sub_pd(permute4(px, n, 1), vox),
              _mm256_sub_pd(permute4(py, n, 1), voy), col);
  V4 acc = _mm256_add_pd(zero, col[0]);
  acc = _mm256_add_pd(acc, col[1]);
  acc = _mm256_add_pd(acc, col[2]);
  if (n == 4) acc = _mm256_add_pd(acc, col[3]);
  const double a2 = _mm256_cvtsd_f64(acc), cx = _mm256_cvtsd_f64(_mm256_permute_pd(acc, 1)),
               cy = _mm_cvtsd_f64(_mm256_extractf128_pd(acc, 1));
  if (!(a2 > 1e-290)) return false;  // the scalar path's vertex mean
  out.centroid = pa.q.apply(Vec2(xi + cx / (3.0 * a2), yi + cy / (3.0 * a2)));
  out.area = 0.5 * a2;
  wall_chain(out, pa, Vec2(xo, yo), Vec2(xi, yi), OverlapTolerance::kLength * f.ra);
  wall_kind(a, f.ra, out);
  return true;
}

#endif

// Every case of the grain–wall overlap, by the general clip: a's polygon copied into a clip buffer,
// clip_line, area_centroid and a walk for the wall's edge. The kind is set where the overlap has
// an area.
void overlap_wall_general(const ConvexPolygon& a, const Pose& pa, const WallFrame& f, Overlap& out) {
  const Vec2& n = f.n;
  const double h = f.h, ra = f.ra;
  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  cur->n = 0;
  for (const Vec2& v : a.vertices()) cur->push(v.x(), v.y(), kSubject);
  if (cur->n < 3) return;  // (a ConvexPolygon has 3 or more; says so to GCC's flow analysis)
  cur->close();
  Box box;
  if (clip_line(cur, tmp, n.x(), n.y(), h, box) == Clip::kEmpty) return;
  const Shape shape = area_centroid(*cur, OverlapTolerance::kLength * ra);
  out.centroid = pa.q.apply(shape.centroid);
  if (!(shape.area > 0.0)) return;
  out.area = shape.area;

  // The chain: the clipper-owned edge.
  const double tol = OverlapTolerance::kLength * ra;
  for (int i = 0; i < cur->n; ++i)
    if (cur->owner[i] == kClipper)
      wall_chain(out, pa, Vec2(cur->x[i], cur->y[i]), Vec2(cur->x[i + 1], cur->y[i + 1]), tol);
  wall_kind(a, ra, out);
}

}  // namespace

bool overlap_detail::overlap_wall_lanes(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall,
                                        Overlap& out) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  WallFrame f;
  return a.size() <= 8 && avx2_enabled() && wall_frame(a, pa, wall, f, out) && wall_lanes(a, pa, f, out);
#else
  (void)a, (void)pa, (void)wall, (void)out;
  return false;
#endif
}

Overlap overlap_detail::overlap_wall_general(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall) {
  Overlap out;
  WallFrame f;
  if (wall_frame(a, pa, wall, f, out)) ratchet::overlap_wall_general(a, pa, f, out);
  return out;
}

Overlap overlap(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall) {
  Overlap out;
  WallFrame f;
  if (!wall_frame(a, pa, wall, f, out)) return out;  // the grain's bounding circle is clear of the wall
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (a.size() <= 8 && (vector_paths() & 2u) != 0 && wall_lanes(a, pa, f, out)) return out;
#endif
  const Vec2& n = f.n;
  const double h = f.h, ra = f.ra;

  // The common case, the grain's polygon cut by the wall line into one run of vertices in the
  // solid: the general path's operations on just the overlap's points (the crossing on the
  // entering edge, the run, the crossing on the leaving edge), without copying the polygon into a
  // clip buffer or walking it again for the wall's edge, which is the last one. Bitwise the
  // general path's result (state hashes). (callgrind: 420 instructions a call before, most of
  // the walls phase of bench step.) Everything else takes the general path.
  const int na = a.size();
  const Vec2* v = a.vertices().data();
  std::uint64_t out_mask = 0;  // bit k: vertex k outside the solid
  double d[ConvexPolygon::kMaxVertices];
  for (int k = 0; k < na; ++k) {
    d[k] = n.x() * v[k].x() + n.y() * v[k].y() - h;
    out_mask |= std::uint64_t(d[k] > 0.0) << k;
  }
  const std::uint64_t all = na == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << na) - 1;
  if (out_mask == all) return out;  // the grain is clear of the solid
  const InsideRun r = out_mask == 0 ? InsideRun{0, 0, 0, false} : inside_run(out_mask, na);
  if (!r.single) {
    overlap_wall_general(a, pa, f, out);
    return out;
  }
  // The overlap's points: the entering crossing, vertices enter+1 … leave, the leaving crossing
  // (clip_known's fast path, value for value), then area_centroid as on the general path.
  ClipPoly poly;
  const int e = r.enter, e1 = e + 1 == na ? 0 : e + 1, l = r.leave, l1 = l + 1 == na ? 0 : l + 1;
  const double ti = d[e] / (d[e] - d[e1]);
  poly.push(v[e].x() + ti * (v[e1].x() - v[e].x()), v[e].y() + ti * (v[e1].y() - v[e].y()), kSubject);
  for (int k = e1, c = 0; c < r.run; ++c, k = k + 1 == na ? 0 : k + 1)
    poly.push(v[k].x(), v[k].y(), kSubject);
  const double to = d[l] / (d[l] - d[l1]);
  poly.push(v[l].x() + to * (v[l1].x() - v[l].x()), v[l].y() + to * (v[l1].y() - v[l].y()), kClipper);
  poly.close();
  const double tol = OverlapTolerance::kLength * ra;
  const Shape shape = area_centroid(poly, tol);
  out.centroid = pa.q.apply(shape.centroid);
  if (!(shape.area > 0.0)) return out;
  out.area = shape.area;
  // The chain: the wall's edge, the last one, from the leaving crossing to the entering one.
  const int m = poly.n;
  wall_chain(out, pa, Vec2(poly.x[m - 1], poly.y[m - 1]), Vec2(poly.x[0], poly.y[0]), tol);
  wall_kind(a, ra, out);
  return out;
}

}  // namespace ratchet

// [SECTION] Public half-plane clip

namespace ratchet {

void clip_half_plane(std::span<const Vec2> in, const Vec2& n, double d, std::vector<Vec2>& out) {
  out.clear();
  if (in.empty() || static_cast<int>(in.size()) >= kCapacity) return;  // (a programming error)
  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  cur->n = 0;
  for (const Vec2& v : in) cur->push(v.x(), v.y(), kSubject);
  cur->close();
  Box box;
  clip_line(cur, tmp, n.x(), n.y(), d, box);
  for (int k = 0; k < cur->n; ++k) out.emplace_back(cur->x[k], cur->y[k]);
}

}  // namespace ratchet
