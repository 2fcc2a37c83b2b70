#include "commands/tracked.h"

#include <algorithm>
#include <cmath>

namespace ratchet::app {

SlipMode slip_mode(const SlipTally& s) {
  const double total = s.total();
  if (total == 0.0 || s.sliding_fraction == 0.0) return SlipMode::kSticks;
  return std::min(s.forward, s.back) > 0.1 * total ? SlipMode::kForwardBack : SlipMode::kSlipStick;
}

SlipTally TrackedHistory::between(double from, double to) const {
  SlipTally s;
  int sliding = 0;
  const TrackedSample* before = nullptr;
  for (const TrackedSample& k : samples) {
    if (k.t_over_t0 < from || k.t_over_t0 > to) continue;
    ++s.samples;
    if (before != nullptr) {
      sliding += k.sliding;
      if (k.formed) {
        ++s.breaks;
      } else {
        const double d = k.xi - before->xi;
        (d > 0 ? s.forward : s.back) += std::abs(d);
        s.net += d;
      }
    }
    before = &k;
  }
  s.sliding_fraction =
      s.samples > 1 ? static_cast<double>(sliding) / static_cast<double>(s.samples - 1) : 0.0;
  return s;
}

std::vector<TrackedHistory> read_tracked(const RunDir& run) {
  const CsvTable& t = run.table("tracked.csv");
  const std::size_t ci = t.col("i"), cj = t.col("j"), ct = t.col("t_over_t0"), cfn = t.col("fn"),
                    cft = t.col("ft"), cxi = t.col("xi"), cc = t.col("cycle"), cs = t.col("sliding");
  const bool has_formed = t.has("formed");  // absent in runs of older versions
  const std::size_t cf = has_formed ? t.col("formed") : 0;
  std::vector<TrackedHistory> out;
  for (std::size_t r = 0; r < t.size(); ++r) {
    const int i = static_cast<int>(t.num(r, ci)), j = static_cast<int>(t.num(r, cj));
    auto it =
        std::find_if(out.begin(), out.end(), [&](const TrackedHistory& h) { return h.i == i && h.j == j; });
    if (it == out.end()) out.push_back({i, j, {}, {}, 0.0, 0}), it = out.end() - 1;
    it->samples.push_back({t.num(r, ct), t.num(r, cfn), t.num(r, cft), t.num(r, cxi),
                           static_cast<int>(t.num(r, cc)), t.text(r, cs) == "1",
                           has_formed && t.text(r, cf) == "1"});
  }
  for (TrackedHistory& h : out) {
    const TrackedSample &a = h.samples.front(), &b = h.samples.back();
    h.cycles = std::max(1, static_cast<int>(std::floor((b.t_over_t0 - a.t_over_t0) / 2.0 + 1e-9)));
    h.all = h.between(-INFINITY, INFINITY);
    h.net_per_cycle = h.all.net / ((b.t_over_t0 - a.t_over_t0) / 2.0);
  }
  return out;
}

}  // namespace ratchet::app
