// The AVX-512 path of the polygon–polygon overlap: the steps of the scalar clipper (overlap.cpp) with
// a polygon of at most 8 vertices held in two registers (x and y lanes), so that each clip is a
// handful of vector operations with no loop over vertices and no data-dependent branch.
//
// It must give bitwise the scalar result. Every floating-point operation is the scalar one, in the
// same order (no FMA: -ffp-contract=off); sums the scalar code takes in sequence are taken in
// sequence here, with −0.0 (an exact identity for +) in the unused lanes; minima and maxima are
// exact in any order. The scalar code's box test, which skips lines that cannot cut, is replaced by
// a bound that says when skipping and clipping agree (clip). Anything off the common path is left
// to the scalar code.
//
// The processor is checked once at run time; the file builds on any x86-64 compiler that knows the
// target attribute, and elsewhere the path is simply absent.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "geometry/overlap_internal.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RATCHET_AVX512_PATH 1
// GCC 12 reports the intrinsics' deliberately undefined pass-through operands as maybe-uninitialized.
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#endif

namespace ratchet {

namespace overlap_detail {

#ifndef RATCHET_AVX512_PATH

bool avx512_enabled() {
  return false;
}
bool avx2_enabled() {
  return false;
}
bool overlap_avx512(const ConvexPolygon&, const Pose&, const ConvexPolygon&, const Pose&, Overlap&) {
  return false;
}

#else

namespace {

// RATCHET_SIMD=off turns the vector paths off (to compare, or to rule them out); "auto" or unset
// uses them where the processor has them. Anything else is a typo, said so once, not silently
// obeyed.
bool simd_allowed() {
  static const bool allowed = [] {
    const char* env = std::getenv("RATCHET_SIMD");
    if (env != nullptr && std::strcmp(env, "off") == 0) return false;
    if (env != nullptr && *env != '\0' && std::strcmp(env, "auto") != 0)
      std::fprintf(stderr, "ratchet: RATCHET_SIMD=%s is neither \"off\" nor \"auto\"; using auto\n", env);
    return true;
  }();
  return allowed;
}

bool detect() {
  if (!simd_allowed()) return false;
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("bmi2") &&
         __builtin_cpu_supports("popcnt");
}

#define RATCHET_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl,bmi,bmi2,popcnt")))

using V = __m512d;

constexpr int kLanes = 8;

// Bits 0 … n−1 set (n ≤ 9).
inline unsigned low(int n) {
  return (1u << n) - 1u;
}

// A polygon of n ≤ 8 vertices, vertex i in lane i; lanes ≥ n hold finite values that no result
// depends on. Bit i of `owner` is the owner of edge i → i+1 (1: a clipping line; 0: b's boundary).
struct Lanes {
  V x, y;
  int n;
  unsigned owner;
};

// Up to 8 consecutive Vec2 deinterleaved into x and y lanes (lanes ≥ n are 0). The masked loads
// read nothing beyond the n points.
RATCHET_AVX512 inline void load_xy(const Vec2* p, int n, V& x, V& y) {
  const double* d = p->data();
  const __mmask8 m_lo = static_cast<__mmask8>(n >= 4 ? 0xFFu : low(2 * n));
  const __mmask8 m_hi = static_cast<__mmask8>(n <= 4 ? 0u : low(2 * (n - 4)));
  const V lo = _mm512_maskz_loadu_pd(m_lo, d);
  const V hi = _mm512_maskz_loadu_pd(m_hi, d + 8);
  x = _mm512_permutex2var_pd(lo, _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), hi);
  y = _mm512_permutex2var_pd(lo, _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15), hi);
}

// Lane permutations: row [n][e] sends lane j to vertex (e + j) mod n of an n-gon. Row [n][1] is
// i → i+1 with n−1 → 0 (vertex i+1, the scalar code's sentinel included); row [n][e] of a clip puts
// vertex e in lane 0. One 8-byte load each, off the chain of bit operations that finds e.
struct RotTable {
  alignas(64) std::uint8_t v[kLanes + 1][kLanes][kLanes];
  constexpr RotTable() : v{} {
    for (int n = 1; n <= kLanes; ++n)
      for (int e = 0; e < kLanes; ++e)
        for (int j = 0; j < kLanes; ++j) v[n][e][j] = static_cast<std::uint8_t>((e + j) % n);
  }
};
constexpr RotTable kRot{};

RATCHET_AVX512 inline __m512i rot_index(int n, int e) {
  return _mm512_cvtepu8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kRot.v[n][e])));
}

RATCHET_AVX512 inline __m512i next_index(int n) {
  return rot_index(n, 1);
}

RATCHET_AVX512 inline double lane(V v, int i) {
  return _mm512_cvtsd_f64(_mm512_permutexvar_pd(_mm512_set1_epi64(i), v));
}

// 0.0 + v[0] + v[1] + … + v[7], added in that order (stopping after v[3] when the rest are −0.0), for three
// vectors at once: column k, the lanes (w[k], x[k], y[k]), is added to a running (a2, cx, cy) in the low
// lanes of a 256-bit register, so each sum is the scalar loop's sequence of roundings.
RATCHET_AVX512 inline __m256d add_columns(__m256d acc, V w, V x, V y, int j) {
  // Lanes 0–2 ← column 2j, lanes 4–6 ← column 2j+1 (lanes 3 and 7 are not used).
  const __m512i iwx = _mm512_setr_epi64(2 * j, 8 + 2 * j, 0, 0, 2 * j + 1, 9 + 2 * j, 0, 0);
  const __m512i iy = _mm512_setr_epi64(0, 0, 2 * j, 0, 0, 0, 2 * j + 1, 0);
  const V cols = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(w, iwx, x), 0x44, iy, y);
  acc = _mm256_add_pd(acc, _mm512_castpd512_pd256(cols));
  return _mm256_add_pd(acc, _mm512_extractf64x4_pd(cols, 1));
}

RATCHET_AVX512 inline void seq_sums(V w, V x, V y, int n, double& sw, double& sx, double& sy) {
  __m256d acc = _mm256_setzero_pd();
  acc = add_columns(acc, w, x, y, 0);
  acc = add_columns(acc, w, x, y, 1);
  if (n > 4) {  // the lanes ≥ n add nothing
    acc = add_columns(acc, w, x, y, 2);
    acc = add_columns(acc, w, x, y, 3);
  }
  alignas(32) double r[4];
  _mm256_store_pd(r, acc);
  sw = r[0], sx = r[1], sy = r[2];
}

enum class Step { kGo, kEmpty, kScalar };

// A line n·x ≤ c, and the distances of points from it, computed as the scalar code does.
struct Line {
  double nx, ny, c;
};

RATCHET_AVX512 inline V distance(V x, V y, const Line& l) {
  return _mm512_sub_pd(
      _mm512_add_pd(_mm512_mul_pd(_mm512_set1_pd(l.nx), x), _mm512_mul_pd(_mm512_set1_pd(l.ny), y)),
      _mm512_set1_pd(l.c));
}

// One clip of p by a line, given the distances d of p's vertices from it (the scalar clip_line's
// fast path); the identity when no vertex is outside. kEmpty: every vertex outside; kScalar: a
// case the scalar code's fast path does not take (more than one outside run), a result of more
// than 8 vertices, or a line the scalar code might skip although a vertex is outside (below).
//
// It also returns, in d_next, the distances of the clipped polygon's vertices from the next line:
// computed for the old vertices and for the crossings before the polygon is known, then moved into
// place by the same permutation as the vertices. Lane by lane these are the values the next clip
// would compute from its own vertices, and the chain of dependent steps loses a multiply and two
// adds per clip.
//
// The scalar code skips a line, once something has been cut, when the box of what is left lies
// inside it. Where no vertex is outside, skipping and clipping agree. Where one is outside by more
// than `sure`, the box cannot be inside either (see sure_outside), so the scalar code clips too.
// Only a vertex outside by less than that — within rounding of the line — is left to the scalar
// code.
// Lanes of a clipped polygon: the old lanes rotated by idx, lane 0 from the crossings' lane ie, and
// the lane m_out from their lane il.
RATCHET_AVX512 inline V place(V old, V crossing, __m512i idx, __m512i ie, __m512i il, __mmask8 m_out) {
  const V v = _mm512_mask_permutexvar_pd(_mm512_permutexvar_pd(idx, old), 1, ie, crossing);
  return _mm512_mask_permutexvar_pd(v, m_out, il, crossing);
}

RATCHET_AVX512 inline Step clip(Lanes& p, V d, const Line& next, V& d_next, double sure, bool& cut) {
  const int n = p.n;
  const unsigned all = low(n);
  d_next = distance(p.x, p.y, next);
  const unsigned om = _mm512_cmp_pd_mask(d, _mm512_setzero_pd(), _CMP_GT_OQ) & all;
  const unsigned far = _mm512_cmp_pd_mask(d, _mm512_set1_pd(sure), _CMP_GT_OQ) & all;
  if (cut && om != 0 && far == 0) return Step::kScalar;
  if (om == 0) return Step::kGo;  // a branch: cheaper than carrying the identity through the chain
  if (om == all) return Step::kEmpty;
  const unsigned after = ((om >> 1) | (om << (n - 1))) & all;  // bit i: vertex i+1 outside
  const unsigned enters = om & ~after, leaves = ~om & after & all;
  if ((enters & (enters - 1)) != 0) return Step::kScalar;
  const int e = __builtin_ctz(enters), l = __builtin_ctz(leaves);  // inside vertices e+1 … l
  int run = l - e;
  run += run <= 0 ? n : 0;
  if (run + 2 > kLanes) return Step::kScalar;

  // Both crossings at once: t, then the point on edge i, in every lane. Lanes other than e and l
  // are never read; the division skips those with a zero denominator, so that no lane raises a
  // floating-point exception (the tests trap them). In lanes e and l it is d[e] − d[e+1] > 0 and
  // d[l] − d[l+1] < 0.
  const __m512i inext = next_index(n);
  const V xn = _mm512_permutexvar_pd(inext, p.x), yn = _mm512_permutexvar_pd(inext, p.y);
  const V den = _mm512_sub_pd(d, _mm512_permutexvar_pd(inext, d));
  const V t = _mm512_maskz_div_pd(_mm512_cmp_pd_mask(den, _mm512_setzero_pd(), _CMP_NEQ_UQ), d, den);
  const V xc = _mm512_add_pd(p.x, _mm512_mul_pd(t, _mm512_sub_pd(xn, p.x)));
  const V yc = _mm512_add_pd(p.y, _mm512_mul_pd(t, _mm512_sub_pd(yn, p.y)));
  const V dc = distance(xc, yc, next);

  // Lane j ← vertex (e + j) mod n; then lane 0 ← the entering crossing, lane run+1 ← the leaving
  // one.
  const __m512i idx = rot_index(n, e);
  const __mmask8 m_out = static_cast<__mmask8>(1u << (run + 1));
  const __m512i ie = _mm512_set1_epi64(e), il = _mm512_set1_epi64(l);
  p.x = place(p.x, xc, idx, ie, il, m_out);
  p.y = place(p.y, yc, idx, ie, il, m_out);
  d_next = place(d_next, dc, idx, ie, il, m_out);
  // Owners: lane 0 keeps the entering edge's owner, lanes 1 … run their vertices', and the
  // leaving crossing starts a clipper edge.
  const unsigned rot = ((p.owner >> e) | (p.owner << (n - e))) & all;
  p.owner = (rot & low(run + 1)) | (1u << (run + 1));
  p.n = run + 2;
  cut = true;
  return Step::kGo;
}

}  // namespace

bool avx512_enabled() {
  static const bool on = detect();
  return on;
}

bool avx2_enabled() {
  static const bool on = [] {
    if (!simd_allowed()) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  }();
  return on;
}

RATCHET_AVX512 bool overlap_avx512(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b,
                                   const Pose& pb, Overlap& out) {
  // The scalar code's prologue.
  PairFrame f;
  const bool meet = frame_pair(a, pa, b, pb, f);
  const Vec2& dr_world = f.dr_world;
  if (!meet) {
    set_normal(out, fallback_normal(-dr_world));
    return true;
  }
  const double ra = f.ra, rb = f.rb, drx = f.drx, dry = f.dry, s = f.s, tol = f.tol;
  const Rot rel = f.rel;

  // b in a's body frame.
  Lanes p;
  {
    V bx, by;
    load_xy(b.vertices().data(), b.size(), bx, by);
    const V rc = _mm512_set1_pd(rel.c), rs = _mm512_set1_pd(rel.s);
    p.x = _mm512_add_pd(_mm512_sub_pd(_mm512_mul_pd(rc, bx), _mm512_mul_pd(rs, by)), _mm512_set1_pd(drx));
    p.y = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(rs, bx), _mm512_mul_pd(rc, by)), _mm512_set1_pd(dry));
    p.n = b.size();
    p.owner = 0;
  }

  // The facing line (the first largest n_k·dr) and the lines b's bounding circle reaches.
  const int na = a.size();
  const __mmask8 valid = static_cast<__mmask8>(low(na));
  int facing;
  std::uint64_t reach_mask;
  V nx, ny, off;  // a's lines in lanes
  {
    load_xy(a.normals().data(), na, nx, ny);
    off = _mm512_maskz_loadu_pd(valid, a.offsets().data());
    const V v = _mm512_add_pd(_mm512_mul_pd(nx, _mm512_set1_pd(drx)), _mm512_mul_pd(ny, _mm512_set1_pd(dry)));
    if (_mm512_mask_cmp_pd_mask(valid, v, v, _CMP_UNORD_Q) != 0) return false;
    const V vm = _mm512_mask_mov_pd(_mm512_set1_pd(-std::numeric_limits<double>::infinity()), valid, v);
    const double best = _mm512_reduce_max_pd(vm);
    facing = __builtin_ctz(_mm512_mask_cmp_pd_mask(valid, vm, _mm512_set1_pd(best), _CMP_EQ_OQ) | 0x100u);
    if (facing >= na) return false;
    reach_mask = _mm512_mask_cmp_pd_mask(valid, _mm512_sub_pd(v, off), _mm512_set1_pd(-rb), _CMP_GT_OQ);
  }
  std::uint64_t todo = rotate_lines(reach_mask, facing, na);

  // How far outside a line a vertex must be for the scalar box test to fail for certain.
  const double sure = sure_outside(ra, rb);
  const Vec2* an = a.normals().data();
  const double* ad = a.offsets().data();
  bool cut = false;
  // The reaching lines in clipping order; the first one's distances are computed here, each
  // later one's by the clip before it.
  auto line_of = [&](std::uint64_t bits) {
    int k = facing + __builtin_ctzll(bits);
    k -= (k >= na) ? na : 0;
    return Line{an[k].x(), an[k].y(), ad[k]};
  };
  if (todo == 0) return false;  // no line reaches b: b inside a, containment
  Line line = line_of(todo);
  V d = distance(p.x, p.y, line);
  while (todo != 0) {
    todo &= todo - 1;
    const Line next = todo != 0 ? line_of(todo) : Line{0.0, 0.0, 0.0};
    V d_next;
    const Step r = clip(p, d, next, d_next, sure, cut);
    d = d_next;
    line = next;
    if (r == Step::kEmpty) {
      set_normal(out, fallback_normal(-dr_world));
      return true;
    }
    if (r == Step::kScalar) return false;
  }

  // Area and centroid by the fan around vertex 0 (the scalar area_centroid), with the sums taken
  // lane by lane in order; −0.0 in the unused lanes adds nothing.
  const int n = p.n;
  const __mmask8 used = static_cast<__mmask8>(low(n));
  const double x0 = lane(p.x, 0), y0 = lane(p.y, 0);
  const __m512i inext = next_index(n);
  const V vx0 = _mm512_set1_pd(x0), vy0 = _mm512_set1_pd(y0);
  const V px = _mm512_sub_pd(p.x, vx0), py = _mm512_sub_pd(p.y, vy0);
  const V qx = _mm512_sub_pd(_mm512_permutexvar_pd(inext, p.x), vx0);
  const V qy = _mm512_sub_pd(_mm512_permutexvar_pd(inext, p.y), vy0);
  const V w = _mm512_sub_pd(_mm512_mul_pd(px, qy), _mm512_mul_pd(py, qx));
  const V neg0 = _mm512_set1_pd(-0.0);
  double a2, cx, cy;
  seq_sums(_mm512_mask_mov_pd(neg0, used, w),
           _mm512_mask_mov_pd(neg0, used, _mm512_mul_pd(w, _mm512_add_pd(px, qx))),
           _mm512_mask_mov_pd(neg0, used, _mm512_mul_pd(w, _mm512_add_pd(py, qy))), n, a2, cx, cy);
  if (!(a2 > 1e-290)) return false;  // no resolvable area: the scalar code takes the vertex mean
  const double area = 0.5 * a2;
  const Vec2 centroid(x0 + cx / (3.0 * a2), y0 + cy / (3.0 * a2));

  // One chain when the owner changes exactly twice: from the clipper to b at `start`, back at `end`.
  int start, end;
  if (!one_chain(p.owner, n, start, end)) return false;
  const double sx = lane(p.x, start), sy = lane(p.y, start), ex = lane(p.x, end), ey = lane(p.y, end);
  const double chx = ex - sx, chy = ey - sy;
  if (!(chx * chx + chy * chy > 16.0 * tol * tol)) return false;
  // The scalar code's epilogue.
  out.area = area;
  out.centroid = pa.q.apply(centroid);
  finish_overlap_one(out, Vec2(sx, sy), Vec2(ex, ey), a, pa, b, dr_world, s, tol);
  return true;
}

#endif

}  // namespace overlap_detail

const char* overlap_path() {
  if (overlap_detail::avx512_enabled()) return "avx512";
  return overlap_detail::avx2_enabled() ? "avx2" : "scalar";
}

}  // namespace ratchet
