// Overlap of convex polygons by Sutherland–Hodgman clipping in the first polygon's body frame.
//
// [SECTION] Clip buffer and one clip step
// [SECTION] Area, centroid, crossings and chains
// [SECTION] Polygon–polygon
// [SECTION] Polygon–half-plane
//
// Rejected alternatives (measured on this machine, see `ratchet bench contacts`): O'Rourke's
// linear-time convex intersection in doubles returns whole-polygon areas on near-degenerate
// contacts and ran 5× slower; a world-frame clipper pays a transform of both polygons and loses the
// exactness of the clipping lines.
#include "ratchet/sim/geometry/overlap.h"

#include <cmath>
#include <limits>

namespace ratchet {

const char* to_string(OverlapKind kind) {
  switch (kind) {
    case OverlapKind::kSeparate: return "separate";
    case OverlapKind::kTouching: return "touching";
    case OverlapKind::kContact: return "contact";
    case OverlapKind::kMultiCrossing: return "multi-crossing";
    case OverlapKind::kContainment: return "containment";
    case OverlapKind::kDegenerate: return "degenerate";
  }
  return "?";
}

namespace {

// [SECTION] Clip buffer and one clip step

constexpr int kCapacity = 2 * ConvexPolygon::kMaxVertices + 2;

// A polygon being clipped. owner[i] says whose boundary the edge p[i] → p[i+1] lies on:
// kSubject (the polygon being clipped) or kClipper (a clipping line).
enum Owner : std::uint8_t { kSubject = 0, kClipper = 1 };

struct ClipPoly {
  int n = 0;
  Vec2 p[kCapacity];
  std::uint8_t owner[kCapacity];
};

// Keeps the part of `in` with n·x − d ≤ 0, given the signed distances dist[i] of its vertices.
// A vertex exactly on the line stays and no intersection is made next to it, so touching input
// produces no duplicate vertices. Branch-free: which case a vertex falls in is as good as random,
// and a mispredicted branch costs more than computing and discarding a candidate.
// (FLOPS per input vertex: 7, one division.)
void clip_step(const ClipPoly& in, const double* dist, ClipPoly& out) {
  int m = 0;
  const int n = in.n;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1 == n) ? 0 : i + 1;
    const double di = dist[i], dj = dist[j];
    const int keep = di <= 0.0;
    const int crosses = (di < 0.0 && dj > 0.0) | (di > 0.0 && dj < 0.0);
    const std::uint8_t own = in.owner[i];
    // A kept vertex on the line whose successor is outside: its edge now runs along the line.
    out.p[m] = in.p[i];
    out.owner[m] = (di == 0.0 && dj > 0.0) ? std::uint8_t(kClipper) : own;
    m += keep;
    const double t = di / (crosses ? di - dj : 1.0);
    out.p[m] = in.p[i] + t * (in.p[j] - in.p[i]);
    out.owner[m] = di < 0.0 ? std::uint8_t(kClipper) : own;
    m += crosses;
  }
  out.n = m;
}

// Clips `cur` by n·x ≤ d into `tmp` and swaps. Returns false when nothing is left.
[[gnu::always_inline]] inline bool clip_line(ClipPoly*& cur, ClipPoly*& tmp, const Vec2& n, double d) {
  double dist[kCapacity];
  bool any_out = false, any_in = false;
  for (int i = 0; i < cur->n; ++i) {
    dist[i] = n.dot(cur->p[i]) - d;
    any_out |= dist[i] > 0.0;
    any_in |= dist[i] <= 0.0;
  }
  if (!any_out) return true;  // the line does not cut
  if (!any_in) {
    cur->n = 0;
    return false;
  }
  clip_step(*cur, dist, *tmp);
  std::swap(cur, tmp);
  return cur->n >= 3;
}

// An axis-aligned box around a polygon: a cheap, tight test of whether a line can cut it.
struct Box {
  Vec2 centre, half;
  static Box of(const ClipPoly& poly) {
    Vec2 lo = poly.p[0], hi = poly.p[0];
    for (int i = 1; i < poly.n; ++i) lo = lo.cwiseMin(poly.p[i]), hi = hi.cwiseMax(poly.p[i]);
    return {0.5 * (lo + hi), 0.5 * (hi - lo)};
  }
  // True when the whole box satisfies n·x ≤ d.
  bool inside(const Vec2& n, double d) const {
    return n.dot(centre) + std::abs(n.x()) * half.x() + std::abs(n.y()) * half.y() <= d;
  }
};

// [SECTION] Area, centroid, crossings and chains

struct Shape {
  double area = 0.0;
  Vec2 centroid = Vec2::Zero();
};

// Fan around vertex 0, relative coordinates. For a sliver with no resolvable area the centroid is
// the vertex mean, so it is never NaN.
Shape area_centroid(const ClipPoly& poly) {
  Shape s;
  const Vec2 o = poly.p[0];
  double a2 = 0.0;
  Vec2 c = Vec2::Zero();
  for (int k = 1; k + 1 < poly.n; ++k) {
    const Vec2 p = poly.p[k] - o, q = poly.p[k + 1] - o;
    const double w = cross(p, q);
    a2 += w;
    c += w * (p + q);
  }
  s.area = 0.5 * a2;
  // For a convex polygon every fan weight is ≥ 0 (up to rounding), so |c / a2| stays within twice
  // the polygon's extent once a2 is not denormal-small: the division cannot overflow.
  if (a2 > 1e-290) {
    s.centroid = o + c / (3.0 * a2);
  } else {
    Vec2 m = Vec2::Zero();
    for (int k = 0; k < poly.n; ++k) m += poly.p[k] - o;
    s.centroid = o + m / poly.n;
  }
  return s;
}

struct Chains {
  int count = 0;
  Vec2 sum = Vec2::Zero();  // Σ (end − start) over subject stretches
  OverlapChain stored[Overlap::kMaxStoredChains];
};

// Walks the overlap boundary, ignoring edges shorter than `tol` (rounding debris such as the tiny
// edges that parallel touching boundaries leave), and collects the maximal runs of subject edges.
// The walk starts after a significant clipper edge, so that no run is split in two.
Chains find_chains(const ClipPoly& poly, double tol) {
  Chains ch;
  const double tol2 = tol * tol;
  const int n = poly.n;
  int first = -1;
  for (int i = 0; i < n && first < 0; ++i) {
    const int j = (i + 1 == n) ? 0 : i + 1;
    if (poly.owner[i] == kClipper && (poly.p[j] - poly.p[i]).squaredNorm() > tol2) first = i;
  }
  if (first < 0) return ch;  // no clipper edge: b inside a
  bool in_run = false;
  Vec2 start = Vec2::Zero(), end = Vec2::Zero();
  int i = first + 1 == n ? 0 : first + 1;
  for (int s = 1; s <= n; ++s) {
    const int j = (i + 1 == n) ? 0 : i + 1;
    const bool subject = poly.owner[i] == kSubject;
    if (s == n || (!subject && in_run && (poly.p[j] - poly.p[i]).squaredNorm() > tol2)) {
      if (in_run) {
        if (ch.count < Overlap::kMaxStoredChains) ch.stored[ch.count] = {start, end};
        ch.sum += end - start;
        ++ch.count;
        in_run = false;
      }
    } else if (subject && (poly.p[j] - poly.p[i]).squaredNorm() > tol2) {
      if (!in_run) in_run = true, start = poly.p[i];
      end = poly.p[j];
    }
    i = j;
  }
  return ch;
}

Vec2 fallback_normal(const Vec2& from_b_to_a) {
  const double l = from_b_to_a.norm();
  return l > 0.0 ? Vec2(from_b_to_a / l) : Vec2(1.0, 0.0);
}

void set_normal(Overlap& o, const Vec2& n_world) {
  o.normal = n_world;
  o.tangent = perp(n_world);
}

}  // namespace

// [SECTION] Polygon–polygon

Overlap overlap(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  Overlap out;
  const Vec2 dr_world = pb.r - pa.r;  // exact for nearby bodies, however far from the origin
  const double ra = a.bounding_radius(), rb = b.bounding_radius();
  const double reach = ra + rb;
  if (dr_world.squaredNorm() > reach * reach) {
    set_normal(out, fallback_normal(-dr_world));
    return out;
  }

  // b in a's body frame.
  const Vec2 dr = pa.q.apply_inv(dr_world);
  const Rot rel = pa.q.relative(pb.q);
  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  const int nb = b.size();
  cur->n = nb;
  for (int k = 0; k < nb; ++k) {
    cur->p[k] = rel.apply(b.vertex(k)) + dr;
    cur->owner[k] = kSubject;
  }

  // Start from the edge of a that faces b: it cuts b down to the overlap region at once, so the
  // later clips work on 3–5 vertices.
  const int na = a.size();
  int facing = 0;
  double best = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < na; ++k) {
    const double v = a.normal(k).dot(dr);
    if (v > best) best = v, facing = k;
  }
  // Before the first cut, b's bounding circle says which lines cannot cut; after it, the box of
  // what is left (a sliver for a shallow contact) says so far more often.
  bool cut = false;
  Box box{};
  for (int m = 0, k = facing; m < na; ++m, k = (k + 1 == na) ? 0 : k + 1) {
    const Vec2& nk = a.normal(k);
    const double dk = a.offset(k);
    if (cut ? box.inside(nk, dk) : nk.dot(dr) - dk <= -rb) continue;
    const int before = cur->n;
    if (!clip_line(cur, tmp, nk, dk)) {
      set_normal(out, fallback_normal(-dr_world));
      return out;
    }
    if (cur->n != before || !cut) box = Box::of(*cur), cut = true;
  }

  const double s = std::max(ra, rb);
  const Shape shape = area_centroid(*cur);
  out.area = std::max(shape.area, 0.0);
  out.centroid = pa.q.apply(shape.centroid);
  if (!(shape.area > 0.0)) {
    out.area = 0.0;
    set_normal(out, fallback_normal(-dr_world));
    return out;
  }

  const Chains ch = find_chains(*cur, OverlapTolerance::kLength * s);
  out.crossings = 2 * ch.count;
  out.chain_count = ch.count;
  for (int c = 0; c < std::min(ch.count, Overlap::kMaxStoredChains); ++c)
    out.chains[c] = {pa.q.apply(ch.stored[c].start), pa.q.apply(ch.stored[c].end)};

  // The chain sum is the integral of b's outward normal over its boundary inside a (rotated by
  // −90°): it points from b into a, and reduces to the chord normal for one chain.
  const double sum_len = ch.sum.norm();
  const bool have_chord = ch.count > 0 && sum_len > OverlapTolerance::kLength * s;
  const Vec2 fallback = fallback_normal(-dr_world);
  if (have_chord)
    set_normal(out, pa.q.apply(Vec2(perp_cw(ch.sum) / sum_len)));
  else
    set_normal(out, fallback);

  if (out.area <= OverlapTolerance::kArea * s * s) {
    out.kind = OverlapKind::kTouching;
  } else if (ch.count == 0 || out.area >= OverlapTolerance::kContainment * std::min(a.area(), b.area())) {
    out.kind = OverlapKind::kContainment;
    set_normal(out, fallback);
  } else if (!have_chord) {
    out.kind = OverlapKind::kDegenerate;
  } else {
    out.kind = ch.count == 1 ? OverlapKind::kContact : OverlapKind::kMultiCrossing;
  }
  return out;
}

// [SECTION] Polygon–half-plane

Overlap overlap(const ConvexPolygon& a, const Pose& pa, const HalfPlane& wall) {
  Overlap out;
  set_normal(out, wall.normal);
  // The solid in a's body frame: {x : n·x ≤ h}.
  const Vec2 n = pa.q.apply_inv(wall.normal);
  const double h = wall.offset - wall.normal.dot(pa.r);
  const double ra = a.bounding_radius();
  if (h <= -ra) return out;  // the grain's bounding circle is clear of the wall

  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  cur->n = a.size();
  for (int k = 0; k < cur->n; ++k) {
    cur->p[k] = a.vertex(k);
    cur->owner[k] = kSubject;
  }
  if (!clip_line(cur, tmp, n, h)) return out;
  const Shape shape = area_centroid(*cur);
  out.centroid = pa.q.apply(shape.centroid);
  if (!(shape.area > 0.0)) return out;
  out.area = shape.area;

  // The chain is the wall line inside the grain: the clipper-owned edge, counter-clockwise around
  // the overlap, so that R₋₉₀(end − start) is the wall normal, as for grain pairs.
  const double tol = OverlapTolerance::kLength * ra;
  for (int i = 0; i < cur->n; ++i) {
    const int j = (i + 1 == cur->n) ? 0 : i + 1;
    if (cur->owner[i] == kClipper && (cur->p[j] - cur->p[i]).squaredNorm() > tol * tol) {
      out.chains[0] = {pa.q.apply(cur->p[i]), pa.q.apply(cur->p[j])};
      out.chain_count = 1;
      out.crossings = 2;
    }
  }
  if (out.area <= OverlapTolerance::kArea * ra * ra)
    out.kind = OverlapKind::kTouching;
  else if (out.chain_count == 0 || out.area >= OverlapTolerance::kContainment * a.area())
    out.kind = OverlapKind::kContainment;
  else
    out.kind = OverlapKind::kContact;
  return out;
}

}  // namespace ratchet

// [SECTION] Public half-plane clip

#include "ratchet/sim/geometry/clip.h"

namespace ratchet {

void clip_half_plane(std::span<const Vec2> in, const Vec2& n, double d, std::vector<Vec2>& out) {
  out.clear();
  if (in.empty() || static_cast<int>(in.size()) >= kCapacity) return;
  ClipPoly bufs[2];
  ClipPoly* cur = &bufs[0];
  ClipPoly* tmp = &bufs[1];
  cur->n = static_cast<int>(in.size());
  for (int k = 0; k < cur->n; ++k) cur->p[k] = in[k], cur->owner[k] = kSubject;
  clip_line(cur, tmp, n, d);
  out.assign(cur->p, cur->p + cur->n);
}

}  // namespace ratchet
