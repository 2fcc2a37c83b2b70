// `ratchet figures DIR`: the paper's figures from a run directory (or a sweep directory), drawn by
// render::Plot and render_frame, each written as a PNG and the CSV it was drawn from, into
// DIR/figures/ (issue 5, section 4).
//
//   run:   fig1a q/p0 vs γ (first 40 cycles), fig1b γ_N vs N, fig1c q/p0 vs Φ, fig1d Φ_N vs N,
//          fig3a (f_n, f_t) with |f_t| = μ f_n, fig3b/fig3c force loops of two tracked contacts
//          with dots at t = 0, t0/2, …, fig3d ξ(t) of one, fig4 the ratchet field over the grains,
//          fig5 n_s vs N
//   sweep: fig2 Δγ/ΔN vs Δσ/p0 (log–log, one marker per sample), fig1b and fig5 per amplitude
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "commands/commands.h"
#include "commands/frame_layers.h"
#include "commands/tracked.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "ratchet/render/canvas.h"
#include "ratchet/render/layers.h"
#include "ratchet/render/plot.h"
#include "ratchet/render/png.h"
#include "rundir/run_dir.h"

namespace ratchet::app {

namespace {

namespace fs = std::filesystem;
using namespace io::text;
using render::Plot;
using render::Series;

struct FiguresOptions {
  std::string dir;
  int width = 1200, height = 900;
  int cycle = -1;       ///< fig4: the cycle whose ratchet field is drawn (default: the last)
  int loop_cycle = -1;  ///< fig3b–d: the cycle of the force loops (default: the last tracked)
  double gain = 500.0;  ///< fig4: arrow length per unit of plastic slip (the paper's 500)
  bool dark = false;
};

class Writer {
 public:
  Writer(const FiguresOptions& o, fs::path out)
      : canvas_(o.width, o.height, o.dark ? render::Theme::kDark : render::Theme::kLight),
        out_(std::move(out)) {
    io::ensure_directory(out_);
  }
  void plot(const std::string& name, const Plot& p) {
    render::write_plot(out_ / (name + ".png"), canvas_, p);
    written_.push_back(name);
  }
  void frame(const std::string& name, const Frame& f, const render::Layers& layers, const std::string& csv) {
    render::write_png(out_ / (name + ".png"), render::render_frame(canvas_, f, layers));
    io::write_atomic(out_ / (name + ".csv"), csv);
    written_.push_back(name);
  }
  void skip(const std::string& name, const std::string& why) { skipped_.push_back(name + ": " + why); }
  const std::vector<std::string>& written() const { return written_; }
  const render::Palette& colors() const { return canvas_.colors(); }
  const std::vector<std::string>& skipped() const { return skipped_; }
  const fs::path& out() const { return out_; }

 private:
  render::Canvas canvas_;
  fs::path out_;
  std::vector<std::string> written_, skipped_;
};

/// Rows of a table where `keep(row)`, as (x, y) columns.
template <class Keep>
std::pair<std::vector<double>, std::vector<double>> pick(const CsvTable& t, const std::string& xs,
                                                         const std::string& ys, Keep keep,
                                                         double x_scale = 1.0, double y_scale = 1.0) {
  const std::size_t cx = t.col(xs), cy = t.col(ys);
  std::vector<double> x, y;
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (!keep(r)) continue;
    const double a = t.num(r, cx), b = t.num(r, cy);
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    x.push_back(a * x_scale), y.push_back(b * y_scale);
  }
  return {x, y};
}

// n_s through the cycles, as the paper's Fig. 5: series.csv's rows of the cycling stage against
// N = (t − t at N = 0) / 2 t0 (cycles.csv's N = 0 row); none without either table or that row.
std::optional<std::pair<std::vector<double>, std::vector<double>>> ns_through_cycles(const RunDir& run) {
  if (!run.has("cycles.csv") || !run.has("series.csv")) return std::nullopt;
  const CsvTable& c = run.table("cycles.csv");
  double t_start = NAN;
  for (std::size_t r = 0; r < c.size(); ++r)
    if (c.num(r, c.col("N")) == 0.0) t_start = c.num(r, c.col("t"));
  if (!std::isfinite(t_start)) return std::nullopt;
  const CsvTable& s = run.table("series.csv");
  const std::size_t stage = s.col("stage"), st = s.col("t"), sn = s.col("n_s");
  std::pair<std::vector<double>, std::vector<double>> xy;
  for (std::size_t r = 0; r < s.size(); ++r)
    if (s.text(r, stage) == "cycle" && std::isfinite(s.num(r, sn)))
      xy.first.push_back((s.num(r, st) - t_start) / (2.0 * run.t0())), xy.second.push_back(s.num(r, sn));
  return xy;
}

void run_figures(const RunDir& run, Writer& w, const FiguresOptions& o) {
  const double p0 = run.p0(), mu = run.mu();
  if (!std::isfinite(p0))
    throw UsageError(run.dir().string() + ": the run's scene has no [protocol]: no figures to draw");
  // Figure 1 from series.csv and cycles.csv.
  if (run.has("series.csv")) {
    const CsvTable& s = run.table("series.csv");
    const std::size_t stage = s.col("stage"), cyc = s.col("cycle");
    const auto first40 = [&](std::size_t r) { return s.text(r, stage) == "cycle" && s.num(r, cyc) < 40; };
    int shown = 0;  // cycles in those rows (the paper shows 40)
    for (std::size_t r = 0; r < s.size(); ++r)
      if (first40(r)) shown = std::max(shown, static_cast<int>(s.num(r, cyc)) + 1);
    const std::string span =
        shown == 1 ? "the first cycle" : "the first " + std::to_string(shown) + " cycles";
    Plot a;
    a.title = "Fig. 1a: shear stress against shear strain, " + span;
    a.x.label = "shear strain γ";
    a.y.label = "q / p0";
    // The series rows (every series_every steps), with the cycle boundaries of cycles.csv put in
    // at their steps: the rows need not fall on them, and a loop should start and end there.
    const auto with_boundaries = [&](const std::string& xs) {
      std::vector<std::tuple<double, double, double>> rows;  // (step, x, q / p0)
      const std::size_t cs = s.col("step"), cx = s.col(xs), cq = s.col("q");
      for (std::size_t r = 0; r < s.size(); ++r)
        if (first40(r) && std::isfinite(s.num(r, cx)) && std::isfinite(s.num(r, cq)))
          rows.emplace_back(s.num(r, cs), s.num(r, cx), s.num(r, cq) / p0);
      if (run.has("cycles.csv")) {
        const CsvTable& cy = run.table("cycles.csv");
        const std::size_t ks = cy.col("step"), kn = cy.col("N"), kx = cy.col(xs), k1 = cy.col("sigma1");
        for (std::size_t r = 0; r < cy.size(); ++r)
          if (cy.num(r, kn) <= shown && std::isfinite(cy.num(r, kx)))
            rows.emplace_back(cy.num(r, ks), cy.num(r, kx), 0.5 * (cy.num(r, k1) - p0) / p0);  // σ2 = p0
      }
      std::stable_sort(rows.begin(), rows.end(),
                       [](const auto& u, const auto& v) { return std::get<0>(u) < std::get<0>(v); });
      std::pair<std::vector<double>, std::vector<double>> xy;
      for (const auto& [step, x, y] : rows) xy.first.push_back(x), xy.second.push_back(y);
      return xy;
    };
    auto [g, q] = with_boundaries("gamma");
    a.line("q(γ)", g, q).width = 1.5;
    if (!g.empty())
      w.plot("fig1a", a);
    else
      w.skip("fig1a", "series.csv has no rows of the cycling stage");
    Plot c;
    c.title = "Fig. 1c: shear stress against volume fraction, " + span;
    c.x.label = "volume fraction Φ";
    c.y.label = "q / p0";
    auto [phi, q2] = with_boundaries("phi");
    c.line("q(Φ)", phi, q2).width = 1.5;
    if (!phi.empty()) w.plot("fig1c", c);
  } else {
    w.skip("fig1a, fig1c", "no series.csv ([output] series_every)");
  }
  if (run.has("cycles.csv") && run.table("cycles.csv").size() == 0) {
    w.skip("fig1b, fig1d, fig5", "cycles.csv has no rows: the run did not reach its cycling stage");
  } else if (run.has("cycles.csv")) {
    const CsvTable& t = run.table("cycles.csv");
    const auto all = [](std::size_t) { return true; };
    Plot b;
    b.title = "Fig. 1b: accumulated shear strain after N cycles";
    b.x.label = "cycles N";
    b.x.min_step = 1.0;
    b.y.label = "γ_N";
    auto [n, g] = pick(t, "N", "gamma", all);
    Series& bs = b.line("γ_N", n, g);
    bs.points = true, bs.size = 6.0;
    w.plot("fig1b", b);
    Plot d;
    d.title = "Fig. 1d: volume fraction after N cycles";
    d.x.label = "cycles N";
    d.x.min_step = 1.0;
    d.y.label = "Φ_N";
    auto [n2, phi] = pick(t, "N", "phi", all);
    Series& ds = d.line("Φ_N", n2, phi);
    ds.points = true, ds.size = 6.0;
    w.plot("fig1d", d);
    const RateReading rr = ratchet_rate(t);
    std::printf(
        "%s: %d cycles; at N = 0: phi %.4f, Z %.3f; at N = %d: gamma %.4e, phi %.4f, Z %.3f; ratcheting rate "
        "(slope of gamma_N over N >= %d) %.3e per cycle\n",
        run.dir().c_str(), rr.cycles, rr.phi0, rr.z0, rr.cycles, rr.gamma, rr.phi, rr.z, (rr.cycles + 1) / 2,
        rr.rate);
    // Fig. 5: n_s through the cycles, as the paper's, which reads off it that n_s rises in each
    // load phase and drops at the turn to unloading: series.csv's rows against the time in cycles,
    // N = (t − t at N = 0) / 2 t0, with each cycle's mean (cycles.csv) at its middle.
    Plot f5;
    f5.title = "Fig. 5: fraction of sliding contacts n_s";
    f5.x.label = "cycles N (t / 2 t0 from the start of cycling)";
    f5.x.min_step = 1.0;
    f5.y.label = "n_s";
    const std::size_t kn = t.col("N");
    if (auto xy = ns_through_cycles(run)) f5.line("n_s (series.csv)", xy->first, xy->second).width = 1.2;
    auto [n3, ns] = pick(t, "N", "n_s_mean", [&](std::size_t r) { return t.num(r, kn) >= 1.0; });
    for (double& x : n3) x -= 0.5;
    f5.markers("mean over cycle N, at N - 1/2", n3, ns).size = 6.0;
    w.plot("fig5", f5);
  } else {
    w.skip("fig1b, fig1d, fig5", "no cycles.csv ([output] cycles)");
  }
  // Figure 3: forces and force loops.
  std::vector<int> cycles;
  if (run.has("cycle_contacts.csv")) {
    const CsvTable& k = run.table("cycle_contacts.csv");
    const std::size_t cn = k.col("N"), cj = k.col("j");
    // The paper's Fig. 3a: the isotropically compressed packing, the state at the start of cycling.
    const int last = 0;
    Plot a;
    a.title = "Fig. 3a: contact forces of the compressed packing (the start of cycling, N = 0)";
    a.x.label = "normal force f_n (k_n l)";
    a.y.label = "tangential force f_t (k_n l)";
    auto [fn, ft] = pick(k, "fn", "ft", [&](std::size_t r) {
      return static_cast<int>(k.num(r, cn)) == last && !k.text(r, cj).empty() &&
             std::isdigit(static_cast<unsigned char>(k.text(r, cj)[0]));
    });
    a.scatter("grain-grain contacts", fn, ft).size = 9.0;
    const double fmax = fn.empty() ? 1.0 : *std::max_element(fn.begin(), fn.end());
    if (std::isfinite(mu)) {  // the Coulomb cone, from its apex at the origin
      a.through(0.0, 0.0, fmax, mu * fmax, "|f_t| = μ f_n").ray = true;
      a.through(0.0, 0.0, fmax, -mu * fmax).ray = true;
    }
    if (fn.empty())
      w.skip("fig3a", "cycle_contacts.csv has no contacts at N = 0: the run did not reach its cycling stage");
    else
      w.plot("fig3a", a);
  } else {
    w.skip("fig3a", "no cycle_contacts.csv ([output] cycle_contacts)");
  }
  if (run.has("tracked.csv")) {
    const std::vector<TrackedHistory> all = read_tracked(run);
    // The cycle of the loops: the paper's are of the quasi-periodic regime "after some loading
    // cycles", one cycle long (dots at t = 0, 0.5 t0, …, 2 t0). Cycle N spans t/t0 in
    // [2 (N − 1), 2 N]; by default the last one the tracked samples cover whole.
    double t_end = 0.0;
    for (const TrackedHistory& h : all) t_end = std::max(t_end, h.samples.back().t_over_t0);
    const int covered = static_cast<int>(std::floor(t_end / 2.0 + 1e-6));  // 0 without samples
    const int n = o.loop_cycle > 0 ? o.loop_cycle : std::max(1, covered);
    if (all.empty()) {
      w.skip("fig3b-d", "tracked.csv has no samples");
    } else if (n > std::max(1, covered)) {
      throw UsageError("--loop-cycle " + std::to_string(n) + ": the tracked contacts cover " +
                       std::to_string(covered) + (covered == 1 ? " cycle" : " cycles"));
    } else {
      const double from = 2.0 * (n - 1), to = 2.0 * n;
      // The paper's two modes: (b) a contact sliding forward in the load phase and back in the
      // unload one, (c) one sliding in one phase and sticking in the other. Of the tracked
      // contacts, the one of each mode that slid most in the cycle; a mode no contact shows is
      // taken by the contact that slid most of those left.
      std::vector<std::size_t> order(all.size());
      for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::vector<SlipTally> tally;
      for (const TrackedHistory& h : all) tally.push_back(h.between(from, to));
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t u, std::size_t v) { return tally[u].total() > tally[v].total(); });
      std::vector<std::size_t> picked;
      for (const SlipMode want : {SlipMode::kForwardBack, SlipMode::kSlipStick}) {
        std::size_t best = all.size();
        for (const std::size_t k : order)
          if (slip_mode(tally[k]) == want && std::find(picked.begin(), picked.end(), k) == picked.end()) {
            best = k;
            break;
          }
        if (best == all.size())
          for (const std::size_t k : order)
            if (std::find(picked.begin(), picked.end(), k) == picked.end()) {
              best = k;
              break;
            }
        if (best < all.size()) picked.push_back(best);
      }
      const auto mode_words = [](const SlipTally& s) {
        switch (slip_mode(s)) {
          case SlipMode::kForwardBack:
            return std::string("slides forward and back");
          case SlipMode::kSlipStick:
            return std::string("slip-stick (slides one way, sticks in between)");
          case SlipMode::kSticks:
            break;
        }
        return std::string("does not slide");
      };
      const char* names[] = {"fig3b", "fig3c"};
      for (std::size_t k = 0; k < 2; ++k) {
        if (k >= picked.size()) {
          w.skip(names[k], "fewer than " + std::to_string(k + 1) + " tracked contacts");
          continue;
        }
        const TrackedHistory& h = all[picked[k]];
        const std::string id = std::to_string(h.i) + ":" + std::to_string(h.j);
        Plot p;
        p.title = std::string("Fig. 3") + static_cast<char>('b' + k) + ": force loop of contact " + id +
                  " in cycle " + std::to_string(n) + ", " + mode_words(tally[picked[k]]);
        p.x.label = "normal force f_n (k_n l)";
        p.y.label = "tangential force f_t = −k_t ξ_e (k_n l)";
        std::vector<double> fn, ft;
        for (const TrackedSample& m : h.samples)
          if (m.t_over_t0 >= from - 1e-9 && m.t_over_t0 <= to + 1e-9) fn.push_back(m.fn), ft.push_back(m.ft);
        p.line("(f_n, f_t)", fn, ft).width = 1.5;
        // Dots at t = 0, t0/2, …, 2 t0 from the cycle's start (the samples nearest to them).
        std::vector<double> dx, dy;
        std::vector<std::string> labels;
        for (int half = 0; half <= 4; ++half) {
          const double at_t = from + 0.5 * half;
          const TrackedSample* best = nullptr;
          for (const TrackedSample& m : h.samples)
            if (best == nullptr || std::abs(m.t_over_t0 - at_t) < std::abs(best->t_over_t0 - at_t)) best = &m;
          if (best == nullptr || std::abs(best->t_over_t0 - at_t) > 0.05) continue;
          dx.push_back(best->fn), dy.push_back(best->ft);
          labels.push_back(half == 0 ? std::string("0") : format("%g", 0.5 * half) + " t0");
        }
        p.markers("t = 0, 0.5 t0, …, 2 t0 into cycle " + std::to_string(n), dx, dy).labels = labels;
        const double fmax = fn.empty() ? 1.0 : *std::max_element(fn.begin(), fn.end());
        if (std::isfinite(mu)) {
          p.through(0.0, 0.0, fmax, mu * fmax, "|f_t| = μ f_n").ray = true;
          p.through(0.0, 0.0, fmax, -mu * fmax).ray = true;
        }
        w.plot(names[k], p);
        // Fig. 3d: ξ(t) of the contact of Fig. 3c, as the paper's (of 3b when only one is tracked),
        // over all its samples, with the cycle of the loops marked.
        if (k == std::min<std::size_t>(1, picked.size() - 1)) {
          Plot x;
          x.title = "Fig. 3d: plastic slip of contact " + id + " (cycle " + std::to_string(n) + " of Fig. 3" +
                    static_cast<char>('b' + k) + " between the marks)";
          x.x.label = "t / t0";
          x.y.label = "plastic slip ξ (l)";
          std::vector<double> tt, xi;
          for (const TrackedSample& m : h.samples) tt.push_back(m.t_over_t0), xi.push_back(m.xi);
          x.line("ξ(t)", tt, xi);
          x.vline(from, "cycle " + std::to_string(n));
          x.vline(to);
          w.plot("fig3d", x);
        }
      }
      std::printf("  fig3b-d: cycle %d of %d (--loop-cycle)\n", n, std::max(1, covered));
    }
  } else {
    w.skip("fig3b-d", "no tracked.csv ([output] track or track_auto)");
  }
  // Figure 4: the ratchet field over the grains.
  if (run.has("cycle_grains.csv") && run.has("cycle_contacts.csv")) {
    cycles = run.frame_cycles();
    const int n = o.cycle >= 0 ? o.cycle : (cycles.empty() ? -1 : cycles.back());
    if (n < 1) {
      w.skip("fig4", "no complete cycle yet");
    } else {
      const Frame f = run.cycle_frame(n);
      render::Layers layers = render::Layers::all(render::GrainFill::kNone);
      layers.forces = false, layers.sliding = false, layers.ratchet = true, layers.strain_set = false;
      layers.ratchet_gain = o.gain;
      std::string csv =
          "# Fig. 4: plastic displacement u = " + format("%g", o.gain) +
          " (xi_N - xi_(N-1)) t at the contact points: the slip during cycle N = " + std::to_string(n) +
          " (the paper's 500 (xi_(N+1) - xi_N) over its cycle N + 1); x, y, ux, uy in l\nx,y,ux,uy\n";
      double longest = 0.0;
      for (const FrameContact& c : f.contacts) {
        if (!std::isfinite(c.dxi_cycle)) continue;
        const Vec2 u = o.gain * c.dxi_cycle * c.tangent();
        longest = std::max(longest, u.norm());
        csv += g17(c.point.x()) + "," + g17(c.point.y()) + "," + g17(u.x()) + "," + g17(u.y()) + "\n";
      }
      w.frame("fig4", f, layers, csv);
      // The paper's gain fits its slow cycles; a faster or smaller sample can draw arrows across it.
      double width = 0.0;
      if (run.has("cycles.csv")) {
        const CsvTable& cy = run.table("cycles.csv");
        const std::size_t cn = cy.col("N"), cw = cy.col("width");
        for (std::size_t r = 0; r < cy.size(); ++r)
          if (static_cast<int>(cy.num(r, cn)) == n) width = cy.num(r, cw);
      }
      if (const std::string note = long_arrows(longest, width, o.gain); !note.empty())
        std::printf("  fig4: %s\n", note.c_str());
    }
  } else {
    w.skip("fig4", "no cycle_grains.csv / cycle_contacts.csv ([output] cycle_contacts)");
  }
}

void sweep_figures(const fs::path& dir, Writer& w) {
  const CsvTable rates = CsvTable::read(dir / "rates.csv");
  const std::size_t ca = rates.col("amplitude"), cs = rates.col("seed"), cr = rates.col("rate");
  Plot f2;
  f2.title = "Fig. 2: ratcheting rate against load amplitude";
  f2.x.label = "Δσ / p0";
  f2.y.label = "Δγ / ΔN";
  f2.x.scale = f2.y.scale = render::Scale::kLog;
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> by_seed;
  int dropped = 0;
  std::map<int, double> unloaded;  // the control without load cycles (amplitude 0): the creep floor
  // Samples whose grains fitted back into their tessellation (Φ0 > kTiled): no voids, far lower
  // rates than a disordered packing's; said in their legend entries, as sweep's table says.
  std::map<int, double> tiled;
  // A run that did not complete has no rate (rates.csv's status; absent in sweeps of older versions).
  const bool has_status = rates.has("status");
  int unfinished = 0;
  for (std::size_t r = 0; r < rates.size(); ++r) {
    if (has_status && rates.text(r, rates.col("status")) != "completed") {
      ++unfinished;
      continue;
    }
    const double a = rates.num(r, ca), rate = rates.num(r, cr);
    if (!(a > 0.0)) {  // no place on a log axis: a horizontal line instead
      if (rate > 0.0) unloaded[static_cast<int>(rates.num(r, cs))] = rate;
      continue;
    }
    if (!(rate > 0.0)) {
      ++dropped;
      continue;
    }
    auto& [x, y] = by_seed[static_cast<int>(rates.num(r, cs))];
    x.push_back(a), y.push_back(rate);
    if (rates.has("phi_0") && rates.num(r, rates.col("phi_0")) > kTiled)
      tiled[static_cast<int>(rates.num(r, cs))] = rates.num(r, rates.col("phi_0"));
  }
  // Each sample's unloaded control in the colour of its markers.
  const std::vector<render::Color>& colors = w.colors().series;
  std::map<int, render::Color> color_of;
  int m = 0;
  for (auto& [seed, xy] : by_seed) {
    const render::Color c = colors[static_cast<std::size_t>(m) % colors.size()];
    const std::string note =
        tiled.count(seed) ? " (Φ0 = " + format("%.4f", tiled[seed]) + ": fitted back into its tessellation)"
                          : "";
    f2.markers("sample " + std::to_string(seed) + note, xy.first, xy.second,
               static_cast<render::Marker>(m++ % 6))
        .color = c;
    color_of[seed] = c;
  }
  for (const auto& [seed, rate] : unloaded) {
    render::RefLine& line = f2.hline(rate, "sample " + std::to_string(seed) + " unloaded (creep)");
    if (color_of.count(seed)) line.color = color_of[seed];
  }
  if (dropped > 0)
    f2.title +=
        " (" + std::to_string(dropped) + (dropped == 1 ? " run" : " runs") + " with rate <= 0 not shown)";
  if (unfinished > 0)
    f2.title += " (" + std::to_string(unfinished) + (unfinished == 1 ? " run" : " runs") + " not completed)";
  if (!by_seed.empty())
    w.plot("fig2", f2);
  else
    w.skip("fig2", "no positive rates in rates.csv");
  // γ_N and n_s per amplitude, first seed.
  Plot b, f5;
  b.title = "Fig. 1b: γ_N against N for each amplitude (first sample): seed";
  b.x.label = "cycles N";
  b.x.min_step = 1.0;
  b.y.label = "γ_N";
  f5.title = "Fig. 5: fraction of sliding contacts for each amplitude (first sample): seed";
  f5.x.label = "cycles N (t / 2 t0 from the start of cycling)";
  f5.x.min_step = 1.0;
  f5.y.label = "n_s";
  bool means = false;  // a run without series.csv: its cycles' means
  std::vector<std::string> amps;
  int seed0 = -1;
  for (std::size_t r = 0; r < rates.size(); ++r) {
    if (seed0 < 0) seed0 = static_cast<int>(rates.num(r, cs));
    if (static_cast<int>(rates.num(r, cs)) == seed0) amps.push_back(rates.text(r, ca));
  }
  b.title += " " + std::to_string(seed0);
  f5.title += " " + std::to_string(seed0);
  // One line per amplitude, each in a colour and a stroke of its own (apart in grey too).
  constexpr render::Dash kStrokes[] = {render::Dash::kSolid, render::Dash::kDashed, render::Dash::kDotted,
                                       render::Dash::kDashDot};
  int line = 0;
  for (const std::string& a : amps) {
    const fs::path cycles = dir / ("seed-" + std::to_string(seed0)) / ("amp-" + a) / "cycles.csv";
    std::error_code ec;
    if (!fs::exists(cycles, ec)) continue;
    const CsvTable t = CsvTable::read(cycles);
    const auto all = [](std::size_t) { return true; };
    auto [n, g] = pick(t, "N", "gamma", all);
    const render::Dash stroke = kStrokes[line++ % 4];
    b.line("Δσ = " + a + " p0", n, g).dash = stroke;
    // n_s through the cycles (series.csv, as the run's Fig. 5) where the run wrote it, else the
    // cycles' means.
    auto xy = ns_through_cycles(RunDir(cycles.parent_path()));
    if (!xy) xy = pick(t, "N", "n_s_mean", all), means = true;
    f5.line("Δσ = " + a + " p0", xy->first, xy->second).dash = stroke;
  }
  if (means) f5.y.label = "n_s (some runs: the mean over each cycle)";
  // γ_N grows with the amplitude by orders of magnitude: on a linear axis the small amplitudes lie
  // flat on zero. A log axis when every γ_N after the first cycle is positive (N = 0, γ = 0, has no
  // place on it and is left out of the line).
  bool positive = !b.series.empty();
  for (const Series& sr : b.series)
    for (std::size_t k = 0; k < sr.x.size(); ++k)
      if (sr.x[k] >= 1.0 && !(sr.y[k] > 0.0)) positive = false;
  if (positive) {
    b.y.scale = render::Scale::kLog;
    b.title += ", log scale";
    for (Series& sr : b.series) {
      std::vector<double> x, y;
      for (std::size_t k = 0; k < sr.x.size(); ++k)
        if (sr.x[k] >= 1.0) x.push_back(sr.x[k]), y.push_back(sr.y[k]);
      sr.x = std::move(x), sr.y = std::move(y);
    }
  }
  w.plot("fig1b", b);
  w.plot("fig5", f5);
}

int run_figures_command(const FiguresOptions& o) {
  const fs::path dir(o.dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw UsageError(o.dir + ": no such directory");
  const bool sweep = fs::exists(dir / "rates.csv", ec);
  std::optional<RunDir> run;
  if (!sweep) {
    run.emplace(dir);
    // Refused before DIR/figures is made: a run without a protocol has none to draw.
    if (!std::isfinite(run->p0()))
      throw UsageError(run->dir().string() + ": the run's scene has no [protocol]: no figures to draw");
    run->warn_if_unfinished("figures");
  }
  Writer w(o, dir / "figures");
  if (sweep)
    sweep_figures(dir, w);
  else
    run_figures(*run, w, o);
  std::printf("wrote %zu figures into %s:", w.written().size(), w.out().c_str());
  for (const std::string& n : w.written()) std::printf(" %s", n.c_str());
  std::printf(" (each .png with its .csv)\n");
  for (const std::string& s : w.skipped()) std::printf("  skipped %s\n", s.c_str());
  return 0;
}

}  // namespace

void add_figures_command(CLI::App& app, Runner& run) {
  auto o = std::make_shared<FiguresOptions>();
  CLI::App* sub = app.add_subcommand("figures", "Draw the paper's figures from a run or sweep directory");
  sub->add_option("dir", o->dir, "run directory (ratchet run) or sweep directory (ratchet sweep)")
      ->required();
  sub->add_option("--width", o->width, "image width in px")
      ->check(CLI::Range(320, 8192))
      ->capture_default_str();
  sub->add_option("--height", o->height, "image height in px")
      ->check(CLI::Range(240, 8192))
      ->capture_default_str();
  sub->add_option("--cycle", o->cycle, "Fig. 4: the cycle whose ratchet field is drawn (default: the last)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--loop-cycle", o->loop_cycle,
                  "Fig. 3b-d: the cycle of the force loops (default: the last the tracked contacts cover)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--gain", o->gain, "Fig. 4: arrow length per unit of plastic slip")
      ->check(positive_number())
      ->capture_default_str();
  sub->add_flag("--dark", o->dark, "dark theme");
  sub->footer(
      "Example: ratchet figures out/paper\n"
      "Writes DIR/figures/fig*.png, each with the CSV it was drawn from (fig1a-d, fig3a-d, fig4, fig5 from a "
      "run;\n"
      "fig2, fig1b, fig5 from a sweep). A figure whose data the run did not record is skipped with the "
      "reason.");
  sub->callback([o, &run] { run = [o] { return run_figures_command(*o); }; });
}

}  // namespace ratchet::app
