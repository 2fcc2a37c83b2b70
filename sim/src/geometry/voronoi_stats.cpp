#include <algorithm>
#include <cmath>

#include "ratchet/sim/geometry/voronoi.h"

namespace ratchet {

VoronoiStats voronoi_stats(const VoronoiSample& sample) {
  VoronoiStats st;
  const int n = static_cast<int>(sample.grains.size());
  st.count = n;
  if (n == 0) return st;
  double sum = 0.0, edges = 0.0, bulk_edges = 0.0;
  int bulk = 0, in_range = 0;
  st.min_edges = sample.grains[0].size();
  st.max_edges = st.min_edges;
  for (int i = 0; i < n; ++i) {
    const int e = sample.grains[i].size();
    sum += sample.grains[i].area();
    edges += e;
    if (!sample.on_border[i]) bulk_edges += e, ++bulk;
    in_range += (e >= 4 && e <= 8);
    st.min_edges = std::min(st.min_edges, e);
    st.max_edges = std::max(st.max_edges, e);
    ++st.edge_histogram[std::min(e, 16)];
  }
  st.mean_area = sum / n;
  double var = 0.0;
  for (const auto& g : sample.grains) var += (g.area() - st.mean_area) * (g.area() - st.mean_area);
  st.area_std = std::sqrt(var / n);
  st.fraction_4_to_8 = static_cast<double>(in_range) / n;
  st.mean_edges = edges / n;
  st.mean_edges_bulk = bulk ? bulk_edges / bulk : std::numeric_limits<double>::quiet_NaN();
  return st;
}

}  // namespace ratchet
