// The only CGAL translation unit of ratchet_sim: a Delaunay triangulation gives each site its
// Voronoi neighbours; the cell is the lattice rectangle clipped by the bisector of each neighbour.
#include "ratchet/sim/geometry/voronoi.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "ratchet/sim/core/random.h"
#include "ratchet/sim/geometry/clip.h"

namespace ratchet {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;

// Neighbour lists, sorted by index so that the clipping order (and hence every rounding) does not
// depend on how CGAL happens to circulate.
std::vector<std::vector<int>> voronoi_neighbours(const std::vector<Vec2>& sites) {
  const int n = static_cast<int>(sites.size());
  std::vector<std::vector<int>> nb(n);
  std::vector<std::pair<K::Point_2, int>> pts;
  pts.reserve(n);
  for (int i = 0; i < n; ++i) pts.emplace_back(K::Point_2(sites[i].x(), sites[i].y()), i);
  Delaunay dt;
  dt.insert(pts.begin(), pts.end());
  if (dt.dimension() < 2) {
    // Fewer than three sites, or all on a line: every other site is a potential neighbour.
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (i != j) nb[i].push_back(j);
    return nb;
  }
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) {
    auto c = dt.incident_vertices(v), done = c;
    do {
      if (!dt.is_infinite(c)) nb[v->info()].push_back(c->info());
    } while (++c != done);
    std::sort(nb[v->info()].begin(), nb[v->info()].end());
  }
  return nb;
}

// Drops vertices within `tol` of their predecessor and vertices on a straight line, which a
// bisector through a rectangle corner or four nearly cocircular sites can leave behind.
std::vector<Vec2> clean(std::vector<Vec2> v, double tol) {
  bool changed = true;
  while (changed && v.size() >= 3) {
    changed = false;
    const int n = static_cast<int>(v.size());
    for (int k = 0; k < n; ++k) {
      const Vec2& prev = v[(k + n - 1) % n];
      const Vec2& cur = v[k];
      const Vec2& next = v[(k + 1) % n];
      const Vec2 e0 = cur - prev, e1 = next - cur;
      const bool repeat = e0.norm() <= tol;
      const bool straight =
          !repeat && e1.norm() > tol && std::abs(cross(e0, e1)) <= 1e-11 * e0.norm() * e1.norm();
      if (repeat || straight) {
        v.erase(v.begin() + k);
        changed = true;
        break;
      }
    }
  }
  return v;
}

}  // namespace

Result<VoronoiSample> make_voronoi_sample(const VoronoiDef& def) {
  using R = Result<VoronoiSample>;
  if (def.nx < 1 || def.ny < 1) return R::failure("the lattice needs nx ≥ 1 and ny ≥ 1");
  if (static_cast<long long>(def.nx) * def.ny > 4'000'000) return R::failure("more than 4 000 000 cells");
  if (!(def.cell > 0.0) || !std::isfinite(def.cell)) return R::failure("the lattice side must be positive");

  VoronoiSample s;
  s.def = def;
  s.width = def.nx * def.cell;
  s.height = def.ny * def.cell;
  Rng rng(def.seed);
  for (int j = 0; j < def.ny; ++j)
    for (int i = 0; i < def.nx; ++i) {
      const double u = rng.uniform(), w = rng.uniform();
      s.sites.emplace_back((i + u) * def.cell, (j + w) * def.cell);
    }

  const auto nb = voronoi_neighbours(s.sites);
  const int n = static_cast<int>(s.sites.size());
  const double tol = 1e-12 * def.cell;
  std::vector<Vec2> cell, next;
  for (int i = 0; i < n; ++i) {
    // Work relative to the site: the bisector offsets are then |q − p|²/2, with no cancellation.
    const Vec2 p = s.sites[i];
    cell = {Vec2(0, 0) - p, Vec2(s.width, 0) - p, Vec2(s.width, s.height) - p, Vec2(0, s.height) - p};
    for (int j : nb[i]) {
      const Vec2 d = s.sites[j] - p;
      clip_half_plane(cell, d, 0.5 * d.squaredNorm(), next);
      std::swap(cell, next);
    }
    cell = clean(std::move(cell), tol);
    bool border = false;
    for (Vec2& v : cell) {
      v += p;
      border |= v.x() <= tol || v.y() <= tol || v.x() >= s.width - tol || v.y() >= s.height - tol;
    }
    Vec2 centroid;
    auto poly = ConvexPolygon::from_vertices(cell, &centroid);
    if (!poly) return R::failure("Voronoi cell " + std::to_string(i) + ": " + poly.error());
    s.grains.push_back(std::move(poly).value());
    s.centroids.push_back(centroid);
    s.on_border.push_back(border);
  }
  return s;
}

}  // namespace ratchet
