#include "world/neighbours.h"

#include <algorithm>
#include <cmath>

namespace ratchet::detail {

void NeighbourList::build(std::span<const Vec2> centroid, std::span<const double> radius) {
  const std::size_t n = centroid.size();
  keys.clear();
  built_at.assign(centroid.begin(), centroid.end());
  ++builds;
  if (n == 0) return;

  // The grid spans the finite centroids. A grain whose centroid is not finite (a run blowing up,
  // which the next health check reports) goes into a cell at the grid's edge (cell 0 for NaN) and
  // makes no pair (its distances are not finite): cast to an integer, its cell index was
  // undefined, and the grid it made could exhaust memory before the check ran.
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();
  bool any = false;
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    rmax = std::max(rmax, radius[i]);
    if (!centroid[i].allFinite()) continue;
    lo = any ? lo.cwiseMin(centroid[i]) : centroid[i];
    hi = any ? hi.cwiseMax(centroid[i]) : centroid[i];
    any = true;
  }
  // Cells no smaller than the largest reach, and never more cells than about 4 per grain (a grain
  // that flew far away must not blow up the grid).
  double cell = 2.0 * rmax + skin;
  const Vec2 extent = hi - lo;  // (not finite only if the span overflows)
  const double min_cell = std::sqrt(std::max(extent.x() * extent.y(), 0.0) / (4.0 * static_cast<double>(n)));
  cell = std::max({cell, min_cell, extent.maxCoeff() / 4096.0, 1e-300});
  // A cell index along an axis of `count` cells: 0 for what is not a number.
  const auto index = [](double v, std::int64_t count) {
    return v >= 0.0 ? (v < static_cast<double>(count - 1) ? static_cast<std::int64_t>(v) : count - 1)
                    : std::int64_t{0};
  };
  const std::int64_t nx = extent.allFinite() ? index(extent.x() / cell, 4098) + 1 : 1;
  const std::int64_t ny = extent.allFinite() ? index(extent.y() / cell, 4098) + 1 : 1;

  // Counting sort of the grains into cells.
  std::vector<std::uint32_t> cell_of(n), start(static_cast<std::size_t>(nx * ny) + 1, 0), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t cx = index((centroid[i].x() - lo.x()) / cell, nx);
    const std::int64_t cy = index((centroid[i].y() - lo.y()) / cell, ny);
    cell_of[i] = static_cast<std::uint32_t>(cy * nx + cx);
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }

  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t cx = cell_of[i] % nx, cy = cell_of[i] / nx;
    for (std::int64_t y = std::max<std::int64_t>(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
      for (std::int64_t x = std::max<std::int64_t>(cx - 1, 0); x <= std::min(cx + 1, nx - 1); ++x) {
        const std::size_t c = static_cast<std::size_t>(y * nx + x);
        for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
          const std::uint32_t j = order[k];
          if (j <= i) continue;
          const double reach = radius[i] + radius[j] + skin;
          if ((centroid[j] - centroid[i]).squaredNorm() < reach * reach)
            keys.push_back(pair_key(static_cast<std::uint32_t>(i), j));
        }
      }
    }
  }
  std::sort(keys.begin(), keys.end());

  // Each grain's pairs, in key order: as the second member (a list), then as the first (a range).
  first.assign(n + 1, 0);
  second_offset.assign(n + 1, 0);
  for (std::uint64_t k : keys) ++first[key_first(k) + 1], ++second_offset[key_second(k) + 1];
  for (std::size_t i = 1; i <= n; ++i) first[i] += first[i - 1], second_offset[i] += second_offset[i - 1];
  second.resize(keys.size());
  std::vector<std::uint32_t> fill(second_offset.begin(), second_offset.end() - 1);
  for (std::uint32_t p = 0; p < keys.size(); ++p) second[fill[key_second(keys[p])]++] = p;
}

void NeighbourList::Farthest::add(double d) {
  if (d > d1)
    d2 = d1, d1 = d;
  else if (d > d2)
    d2 = d;
}

void NeighbourList::farthest(std::span<const Vec2> centroid, std::size_t begin, std::size_t end, bool down,
                             Farthest& f) const {
  if (built_at.size() != centroid.size()) return;  // stale_after says so
  if (down) {
    for (std::size_t i = end; i-- > begin;) f.add((centroid[i] - built_at[i]).squaredNorm());
    return;
  }
  for (std::size_t i = begin; i < end; ++i) f.add((centroid[i] - built_at[i]).squaredNorm());
}

bool NeighbourList::stale_after(std::span<const Vec2> centroid, const Farthest& f) const {
  if (skin <= 0.0 || built_at.size() != centroid.size()) return true;
  if (!(f.d1 < 1e300)) return true;  // non-finite: let the health check report it after a rebuild
  return std::sqrt(f.d1) + std::sqrt(f.d2) >= skin;
}

}  // namespace ratchet::detail
