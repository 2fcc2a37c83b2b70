// StrainGauge: Delaunay triangulation of the strain set (CGAL, one of the two CGAL translation
// units) and the area-weighted displacement gradient (sim/measure/strain.h).
#include "ratchet/sim/measure/strain.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>

namespace ratchet {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;

constexpr double kSliverRatio = 0.35;

double triangle_area(const Vec2& a, const Vec2& b, const Vec2& c) {
  return 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

/// 2 r_in / R_circ: 1 for an equilateral triangle, → 0 for a sliver.
double radius_ratio(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
  const double area = std::abs(triangle_area(a, b, c));
  if (area <= 0.0) return 0.0;
  const double s = 0.5 * (la + lb + lc);
  const double r_in = area / s, r_circ = la * lb * lc / (4.0 * area);
  return 2.0 * r_in / r_circ;
}
}  // namespace

StrainReading strain_reading(const Mat2& gradient) {
  StrainReading r;
  r.gradient = gradient;
  r.strain = 0.5 * (gradient + gradient.transpose());
  const double a = r.strain(0, 0), d = r.strain(1, 1), b = r.strain(0, 1);
  const double mean = 0.5 * (a + d), radius = std::hypot(0.5 * (a - d), b);
  r.e1 = mean + radius, r.e2 = mean - radius;
  r.gamma = 2.0 * radius;
  r.volumetric = a + d;
  r.rotation = 0.5 * (gradient(1, 0) - gradient(0, 1));
  return r;
}

Result<StrainGauge> StrainGauge::create(std::span<const Vec2> reference, Vec2 centre, double radius) {
  std::vector<int> ids;
  for (std::size_t i = 0; i < reference.size(); ++i)
    if ((reference[i] - centre).norm() <= radius) ids.push_back(static_cast<int>(i));
  return create_from_ids(reference, std::move(ids));
}

Result<StrainGauge> StrainGauge::create_from_ids(std::span<const Vec2> reference, std::vector<int> ids) {
  using R = Result<StrainGauge>;
  if (ids.size() < 3)
    return R::failure("strain set: " + std::to_string(ids.size()) + " grains, at least 3 needed");
  std::vector<std::pair<K::Point_2, int>> points;
  for (const int id : ids) {
    if (id < 0 || static_cast<std::size_t>(id) >= reference.size())
      return R::failure("strain set: grain id out of range");
    points.emplace_back(K::Point_2(reference[id].x(), reference[id].y()), id);
  }
  Delaunay dt(points.begin(), points.end());

  // Faces as id triples (counter-clockwise), then peel hull slivers.
  std::vector<std::array<int, 3>> tris;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f)
    tris.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  // A canonical order, so the result does not depend on CGAL's face order.
  for (auto& t : tris) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(tris.begin(), tris.end());
  std::vector<bool> keep(tris.size(), true);
  for (bool changed = true; changed;) {
    changed = false;
    std::map<std::pair<int, int>, int> edge_count;
    for (std::size_t t = 0; t < tris.size(); ++t) {
      if (!keep[t]) continue;
      for (int e = 0; e < 3; ++e) {
        const int a = tris[t][e], b = tris[t][(e + 1) % 3];
        ++edge_count[{std::min(a, b), std::max(a, b)}];
      }
    }
    for (std::size_t t = 0; t < tris.size(); ++t) {
      if (!keep[t]) continue;
      bool on_hull = false;
      for (int e = 0; e < 3; ++e) {
        const int a = tris[t][e], b = tris[t][(e + 1) % 3];
        on_hull = on_hull || edge_count[{std::min(a, b), std::max(a, b)}] == 1;
      }
      const auto& p = tris[t];
      if (on_hull && radius_ratio(reference[p[0]], reference[p[1]], reference[p[2]]) < kSliverRatio) {
        keep[t] = false;
        changed = true;
      }
    }
  }

  StrainGauge g;
  g.ids_ = std::move(ids);
  std::sort(g.ids_.begin(), g.ids_.end());
  g.reference_.assign(reference.begin(), reference.end());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    if (!keep[t]) continue;
    const auto& p = tris[t];
    const Vec2 &x0 = reference[p[0]], &x1 = reference[p[1]], &x2 = reference[p[2]];
    const double area = triangle_area(x0, x1, x2);
    if (!(area > 0.0)) continue;
    Mat2 X;
    X.col(0) = x1 - x0, X.col(1) = x2 - x0;
    g.triangles_.push_back(p);
    g.inverse_.push_back(X.inverse());
    g.weight_.push_back(area);
    g.area_ += area;
  }
  if (g.triangles_.empty()) return R::failure("strain set: every triangle is degenerate");
  for (double& w : g.weight_) w /= g.area_;
  return g;
}

StrainReading StrainGauge::measure(std::span<const Vec2> positions) const {
  Mat2 h = Mat2::Zero();
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const auto& p = triangles_[t];
    const Vec2 u0 = positions[p[0]] - reference_[p[0]];
    Mat2 U;
    U.col(0) = positions[p[1]] - reference_[p[1]] - u0;
    U.col(1) = positions[p[2]] - reference_[p[2]] - u0;
    h += weight_[t] * (U * inverse_[t]);
  }
  return strain_reading(h);
}

}  // namespace ratchet
