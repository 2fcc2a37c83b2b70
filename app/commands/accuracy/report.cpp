// The accuracy study's report (commands/accuracy/study.h): the table (CSV, Markdown), the log–log
// plot of error against cost with the Pareto front, and the printed summary.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "commands/accuracy/study.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "ratchet/render/canvas.h"
#include "ratchet/render/plot.h"
#include "ratchet/render/png.h"

namespace ratchet::app::accuracy {

namespace fs = std::filesystem;
using namespace io::text;

namespace {

std::string num(const char* f, double v) {
  return std::isfinite(v) ? format(f, v) : std::string("-");
}
std::string pct(double v) {
  return std::isfinite(v) ? format("%.3g %%", 100.0 * v) : std::string("-");
}
std::string csv_num(double v) {
  return std::isfinite(v) ? g17(v) : std::string();
}

/// Short point labels of the plot: the knob that moved.
std::string short_label(const Row& r) {
  const Setting& s = r.outcome.setting;
  if (r.in_dt_sweep)
    return std::string(s.integrator == IntegratorKind::kGear5 ? "G5 " : "V ") + format("%g", s.dt);
  if (r.in_t0_sweep) return "t0 " + format("%g", s.t0);
  if (r.in_skin_sweep) return "skin " + format("%g", s.skin);
  return std::string(s.integrator == IntegratorKind::kGear5 ? "G5 " : "V ") + format("%g", s.dt) + " t0 " +
         format("%g", s.t0);
}

/// The rows of one integrator's dt sweep, by decreasing dt.
std::vector<const Row*> dt_sweep(const Study& st, IntegratorKind k) {
  std::vector<const Row*> out;
  for (const double dt : st.grid.dts)
    for (const Row& r : st.rows)
      if (r.in_dt_sweep && r.outcome.setting.integrator == k && r.outcome.setting.dt == dt) out.push_back(&r);
  return out;
}

std::vector<const Row*> t0_sweep(const Study& st) {
  std::vector<const Row*> out;
  for (const double t0 : st.grid.t0s)
    for (const Row& r : st.rows)
      if (r.in_t0_sweep && r.outcome.setting.t0 == t0) out.push_back(&r);
  return out;
}

std::vector<const Row*> skin_sweep(const Study& st) {
  std::vector<const Row*> out;
  for (const double skin : st.grid.skins)
    for (const Row& r : st.rows)
      if (r.in_skin_sweep && r.outcome.setting.skin == skin) out.push_back(&r);
  return out;
}

const Row& ref_row(const Study& st) {
  return st.rows[static_cast<std::size_t>(st.reference)];
}

/// The findings, one paragraph each (plain text, also used as Markdown).
std::vector<std::string> findings(const Study& st) {
  std::vector<std::string> out;
  const Outcome& ref = ref_row(st).outcome;
  out.push_back("Reference: " + ref.setting.label() + ", K = " + std::to_string(st.cycles) +
                " cycles after a hold of " + format("%g", st.hold) +
                " t_s: gamma_K = " + num("%.6e", ref.gamma_k()) + ", Phi_K = " + num("%.6f", ref.phi) +
                ", dgamma_K = " + num("%.4e", ref.dgamma()) + ", mean |f_n| = " + num("%.5e", ref.mean_fn) +
                " k_n l, " + std::to_string(ref.dxi.size()) + " contacts in the ratchet field; " +
                num("%.1f", ref.seconds_per_cycle()) + " CPU s per cycle (" +
                num("%.1f", ref.wall_seconds_per_cycle()) + " s wall).");
  if (st.reference_vs_verify) {
    const Errors& e = *st.reference_vs_verify;
    // The smallest error of any other setting against the finer run.
    double best = HUGE_VAL;
    std::string who;
    for (const Row& r : st.rows) {
      if (&r == &ref_row(st) || !r.outcome.ok) continue;
      const double x = compare(r.outcome, *st.verify).gamma;
      if (std::isfinite(x) && x < best) best = x, who = r.outcome.setting.label();
    }
    out.push_back("Reference check: against a finer run (" + st.verify->setting.label() +
                  ") the reference's gamma_K differs by " + pct(e.gamma) + "; the closest other setting (" +
                  who + ") by " + pct(best) + ".");
  } else if (st.verify) {
    out.push_back("Reference check: the finer run (" + st.verify->setting.label() +
                  ") failed: " + st.verify->failure);
  }
  // Time-step convergence.
  for (const IntegratorKind k : st.grid.integrators) {
    const std::vector<const Row*> rows = dt_sweep(st, k);
    std::vector<double> g;
    std::string line =
        std::string(integrator_name(k)) + ", dt sweep at t0 = " + format("%g", st.grid.dt_sweep_t0) +
        ": gamma_K error against Gear-5 at dt = " + format("%g", st.grid.dt_reference.dt) + " (same t0):";
    bool any = false;
    for (const Row* r : rows) {
      line += " dt " + format("%g", r->outcome.setting.dt) + ": " +
              (r->outcome.ok ? num("%.2e", r->vs_dt_reference.gamma) : std::string("unstable")) + ";";
      if (r->outcome.ok) g.push_back(r->outcome.gamma_k());
      any = true;
    }
    if (!any) continue;
    const std::vector<double> p = successive_orders(g);
    if (!p.empty()) {
      line += " observed order from successive halvings:";
      for (const double v : p) line += " " + num("%.2f", v);
    }
    out.push_back(line);
  }
  // The quasi-static check.
  const std::vector<const Row*> t0s = t0_sweep(st);
  double t0_change = kNaN;  // the last doubling's change of γ_K: how far the reference's t0 is converged
  if (t0s.size() >= 2) {
    std::string line = "Quasi-static check (" + std::string(integrator_name(st.grid.base.integrator)) +
                       ", dt = " + format("%g", st.grid.base.dt) + "): doubling t0 changes gamma_K by";
    for (std::size_t i = 0; i + 1 < t0s.size(); ++i) {
      const Outcome &a = t0s[i]->outcome, &b = t0s[i + 1]->outcome;
      if (!a.ok || !b.ok) continue;
      t0_change = std::abs(b.gamma_k() - a.gamma_k()) / std::abs(b.gamma_k());
      line += " " + pct(t0_change) + " (t0 " + format("%g", a.setting.t0) + " -> " +
              format("%g", b.setting.t0) + ", dgamma_K by " +
              pct(std::abs(b.dgamma() - a.dgamma()) / std::abs(b.dgamma())) + ");";
    }
    out.push_back(line);
    if (t0_change > st.tolerance)
      out.push_back(
          "WARNING: the reference is not converged in t0: the last doubling of t0 still changes "
          "gamma_K by " +
          pct(t0_change) + ", more than the tolerance " + pct(st.tolerance) +
          ". The errors above are against a reference about that far from the slow-loading "
          "limit; add a longer t0 (--t0) for a reference within the tolerance.");
  }
  if (st.grid.dts.size() < 2)
    out.push_back("WARNING: one time step only (dt " +
                  format("%g", st.grid.dts.empty() ? 0.0 : st.grid.dts[0]) +
                  "): the reference's own time-step error is not measured; give --dt a finer one too.");
  // Skins: identical results, different cost.
  const std::vector<const Row*> skins = skin_sweep(st);
  if (skins.size() >= 2) {
    bool same = true;
    std::string costs;
    for (const Row* r : skins) {
      same = same && r->outcome.ok && r->outcome.state_hash == skins.front()->outcome.state_hash;
      costs += " skin " + format("%g", r->outcome.setting.skin) + ": " +
               num("%.2f", r->outcome.seconds_per_cycle()) + " s;";
    }
    out.push_back(
        std::string("Neighbour-list skin: the final states are ") +
        (same ? "bitwise identical (the same state hash " + hex(skins.front()->outcome.state_hash) + ")"
              : "NOT identical (state hashes differ)") +
        ", so every error is the same; cost per cycle:" + costs);
  }
  // The recommendation and the scene's own setting.
  const double ref_cost = ref.seconds_per_cycle();
  if (st.recommended >= 0) {
    const Row& r = st.rows[static_cast<std::size_t>(st.recommended)];
    out.push_back("Recommendation (tolerance " + pct(st.tolerance) +
                  " on gamma_K): " + r.outcome.setting.label() + ", error " + pct(r.vs_reference.gamma) +
                  ", " + num("%.2f", r.outcome.seconds_per_cycle()) + " CPU s per cycle, " +
                  num("%.1f", ref_cost / r.outcome.seconds_per_cycle()) + "x less than the reference" +
                  (t0_change > st.tolerance ? " (a reference not converged in t0: see the warning)." : ".") +
                  " Its other errors: Phi_K " + pct(r.vs_reference.phi) + ", dgamma_K " +
                  pct(r.vs_reference.dgamma) + ", |f_n| " + pct(r.vs_reference.fn) + ".");
  } else {
    out.push_back("Recommendation: no setting keeps gamma_K within " + pct(st.tolerance) +
                  " of the reference.");
  }
  if (st.base >= 0) {
    const Row& b = st.rows[static_cast<std::size_t>(st.base)];
    out.push_back("The scene's own setting (" + b.outcome.setting.label() + "): " +
                  (b.outcome.ok ? "error " + pct(b.vs_reference.gamma) + " on gamma_K, " +
                                      num("%.2f", b.outcome.seconds_per_cycle()) + " CPU s per cycle, " +
                                      num("%.1f", ref_cost / b.outcome.seconds_per_cycle()) +
                                      "x less than the reference" +
                                      (b.on_front ? " (on the Pareto front)." : " (not on the Pareto front).")
                                : "FAILED: " + b.outcome.failure));
  }
  return out;
}

/// The plot, and its point labels apart: the plot module puts a label up and to the right of its
/// point, where the labels of a dt sweep's neighbours collide, so draw_labels() places them.
struct Figure {
  render::Plot plot;
  std::vector<double> label_x, label_y;
  std::vector<std::string> labels;
};

Figure make_figure(const Study& st) {
  Figure f;
  render::Plot& p = f.plot;
  p.title = "What accuracy costs: " + one_line(st.scene_name) + ", gamma after " + std::to_string(st.cycles) +
            " cycles";
  p.x.label = "CPU time per cycle (s)";
  p.x.scale = render::Scale::kLog;
  p.y.label = "relative error of gamma_K against the reference";
  p.y.scale = render::Scale::kLog;
  p.y.margin = 0.12;
  p.legend = render::LegendPos::kAuto;
  struct Group {
    std::string name;
    render::Marker marker;
    std::vector<double> x, y;
    std::vector<std::string> labels;
  };
  std::vector<Group> groups;
  for (const IntegratorKind k : st.grid.integrators)
    groups.push_back({std::string(integrator_name(k)) + ", dt sweep",
                      k == IntegratorKind::kGear5 ? render::Marker::kCircle : render::Marker::kSquare,
                      {},
                      {},
                      {}});
  groups.push_back({"t0 sweep", render::Marker::kTriangle, {}, {}, {}});
  groups.push_back({"skin sweep", render::Marker::kDiamond, {}, {}, {}});
  for (std::size_t i = 0; i < st.rows.size(); ++i) {
    const Row& r = st.rows[i];
    if (static_cast<int>(i) == st.reference || !r.outcome.ok || !(r.vs_reference.gamma > 0.0)) continue;
    std::size_t g = groups.size() - 1;
    if (r.in_dt_sweep) {
      const auto it =
          std::find(st.grid.integrators.begin(), st.grid.integrators.end(), r.outcome.setting.integrator);
      g = static_cast<std::size_t>(it - st.grid.integrators.begin());
    } else if (r.in_t0_sweep) {
      g = groups.size() - 2;
    }
    groups[g].x.push_back(r.outcome.seconds_per_cycle());
    groups[g].y.push_back(r.vs_reference.gamma);
    groups[g].labels.push_back(short_label(r));
  }
  std::vector<double> fx, fy;
  for (const int i : st.front) {
    const Row& r = st.rows[static_cast<std::size_t>(i)];
    if (r.vs_reference.gamma > 0.0)
      fx.push_back(r.outcome.seconds_per_cycle()), fy.push_back(r.vs_reference.gamma);
  }
  if (!fx.empty()) p.line("Pareto front", fx, fy).width = 2.5;
  for (Group& g : groups) {
    if (g.x.empty()) continue;
    render::Series& s = p.markers(g.name, g.x, g.y, g.marker);
    s.labels = g.labels;
    s.size = 11.0;
    f.label_x.insert(f.label_x.end(), g.x.begin(), g.x.end());
    f.label_y.insert(f.label_y.end(), g.y.begin(), g.y.end());
    f.labels.insert(f.labels.end(), g.labels.begin(), g.labels.end());
  }
  if (st.recommended >= 0 && st.recommended != st.reference) {
    const Row& r = st.rows[static_cast<std::size_t>(st.recommended)];
    if (r.vs_reference.gamma > 0.0)
      p.markers("recommended", {r.outcome.seconds_per_cycle()}, {r.vs_reference.gamma}, render::Marker::kPlus)
          .size = 24.0;
  }
  p.hline(st.tolerance, "tolerance " + pct(st.tolerance));
  render::RefLine& ref = p.vline(ref_row(st).outcome.seconds_per_cycle(), "reference (error 0)");
  ref.dashed = false;
  ref.color = render::Color::hex(0x444444);
  return f;
}

/// Point labels placed greedily: for each point the first of eight spots around it whose text box
/// overlaps no label placed before, no marker and stays in the axes box (else the first spot).
void draw_labels(render::Canvas& canvas, const render::PlotLayout& l, const Figure& f) {
  const double size = 0.75 * l.text_size, off = 0.6 * 11.0 * l.unit + 2.0, half = 0.5 * 11.0 * l.unit + 1.0;
  std::vector<render::PixelRect> taken;
  std::vector<render::PixelPos> pts;
  for (std::size_t k = 0; k < f.labels.size(); ++k)
    if (const auto p = l.to_pixel(f.label_x[k], f.label_y[k])) pts.push_back(*p);
  for (const render::PixelPos& p : pts) taken.push_back({p.x - half, p.y - half, p.x + half, p.y + half});
  const auto overlaps = [](const render::PixelRect& a, const render::PixelRect& b) {
    return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
  };
  const render::Color ink = canvas.colors().foreground;
  for (std::size_t k = 0; k < f.labels.size(); ++k) {
    const auto p = l.to_pixel(f.label_x[k], f.label_y[k]);
    if (!p || !l.box.contains(*p)) continue;
    const render::PixelPos ts = canvas.text_size(f.labels[k], size);
    // Spots: the text box's corner nearest the point, up-right first, then the same farther out;
    // if none is free, the one that overlaps least.
    std::vector<render::PixelRect> spots;
    for (const double d : {off, 2.5 * off}) {
      const double dx[8] = {d, d, -d - ts.x, -d - ts.x, d, -d - ts.x, -0.5 * ts.x, -0.5 * ts.x};
      const double dy[8] = {-d - ts.y, d, -d - ts.y, d, -0.5 * ts.y, -0.5 * ts.y, -d - ts.y, d};
      for (int s = 0; s < 8; ++s)
        spots.push_back({p->x + dx[s], p->y + dy[s], p->x + dx[s] + ts.x, p->y + dy[s] + ts.y});
    }
    render::PixelRect chosen = spots.front();
    double least = HUGE_VAL;
    for (const render::PixelRect& r : spots) {
      if (r.x0 < l.box.x0 || r.x1 > l.box.x1 || r.y0 < l.box.y0 || r.y1 > l.box.y1) continue;
      double area = 0.0;
      for (const render::PixelRect& t : taken)
        if (overlaps(r, t))
          area +=
              (std::min(r.x1, t.x1) - std::max(r.x0, t.x0)) * (std::min(r.y1, t.y1) - std::max(r.y0, t.y0));
      if (area < least) least = area, chosen = r;
      if (area == 0.0) break;
    }
    taken.push_back(chosen);
    canvas.text({chosen.x0, chosen.y0}, f.labels[k], ink, size);
  }
}

}  // namespace

std::string summary(const Study& st) {
  // err gamma_K and the others: against the reference (the finest dt at the longest t0); dt err:
  // gamma_K against the finest dt at the row's own t0, for the rows of the dt sweep, whose t0 is
  // shorter than the reference's (there the first column is mostly the t0's error).
  std::string s = "\n" + std::string(46, ' ') +
                  " CPU s/cyc  us/step   err gamma_K  err Phi_K  err dgamma_K  err |f_n|  "
                  "err dxi (shared)    dt err    front\n";
  for (const Row& r : st.rows) {
    const Outcome& o = r.outcome;
    char line[512];
    if (!o.ok) {
      std::snprintf(line, sizeof line, "%-46s FAILED: %s\n", o.setting.label().c_str(),
                    one_line(o.failure).c_str());
    } else {
      std::snprintf(line, sizeof line, "%-46s %8.2f %9.1f %12s %10s %13s %10s %10s (%4d) %9s  %s\n",
                    o.setting.label().c_str(), o.seconds_per_cycle(), o.us_per_step(),
                    num("%.3e", r.vs_reference.gamma).c_str(), num("%.2e", r.vs_reference.phi).c_str(),
                    num("%.3e", r.vs_reference.dgamma).c_str(), num("%.2e", r.vs_reference.fn).c_str(),
                    num("%.2e", r.vs_reference.xi).c_str(), r.vs_reference.shared,
                    r.in_dt_sweep ? num("%.2e", r.vs_dt_reference.gamma).c_str() : "",
                    &r == &st.rows[static_cast<std::size_t>(st.reference)] ? "reference"
                    : r.on_front                                           ? "*"
                                                                           : "");
    }
    s += line;
  }
  s += "\n";
  for (const std::string& f : findings(st)) s += f + "\n";
  return s;
}

void write_report(const Study& st) {
  // The table as CSV.
  std::string csv = "# ratchet bench accuracy " + one_line(st.scene_path) + " (" + one_line(st.scene_name) +
                    "): K = " + std::to_string(st.cycles) +
                    " cycles from the prepared sample after a hold of " + format("%g", st.hold) +
                    " t_s; reference " + ref_row(st).outcome.setting.label() + "\n";
  csv +=
      "# units: dt, t0 in t_s; skin in l; s_per_cycle in s (CPU time of the cycling, all threads: what a "
      "setting costs, steadier than the wall time on a shared machine; wall_s_per_cycle beside it, " +
      std::to_string(ref_row(st).outcome.threads) +
      " thread(s)); mean_fn in k_n l. err_*: against the reference: relative for gamma_K, dgamma_K (the last "
      "cycle's), mean_fn; absolute for phi; relative L2 over the shared contacts for dxi (each contact's "
      "plastic "
      "slip change over the last cycle). dt_err_gamma: relative error of gamma_K against Gear-5 at the "
      "smallest dt "
      "and the same t0. pareto: 1 on the front of s_per_cycle against err_gamma; cached: 1 = measured by an "
      "earlier "
      "invocation\n";
  csv +=
      "setting,integrator,dt,t0,skin,status,cycles,steps,s_per_cycle,us_per_step,gamma,phi,dgamma,mean_fn,"
      "err_gamma,err_phi,err_dgamma,err_fn,err_xi,shared_contacts,reference_contacts,dt_err_gamma,state_hash,"
      "pareto,"
      "reference,recommended,cached,wall_s_per_cycle\n";
  for (std::size_t i = 0; i < st.rows.size(); ++i) {
    const Row& r = st.rows[i];
    const Outcome& o = r.outcome;
    const Errors& e = r.vs_reference;
    csv += o.setting.id() + "," + integrator_key(o.setting.integrator) + "," + g17(o.setting.dt) + "," +
           g17(o.setting.t0) + "," + g17(o.setting.skin) + "," + (o.ok ? "ok" : "failed") + "," +
           std::to_string(o.cycles) + "," + std::to_string(o.steps) + "," + csv_num(o.seconds_per_cycle()) +
           "," + csv_num(o.us_per_step()) + "," + csv_num(o.gamma_k()) + "," + csv_num(o.phi) + "," +
           csv_num(o.dgamma()) + "," + csv_num(o.mean_fn) + "," + csv_num(e.gamma) + "," + csv_num(e.phi) +
           "," + csv_num(e.dgamma) + "," + csv_num(e.fn) + "," + csv_num(e.xi) + "," +
           std::to_string(e.shared) + "," + std::to_string(e.reference_n) + "," +
           csv_num(r.in_dt_sweep ? r.vs_dt_reference.gamma : kNaN) + "," + hex(o.state_hash) + "," +
           (r.on_front ? "1" : "0") + "," + (static_cast<int>(i) == st.reference ? "1" : "0") + "," +
           (static_cast<int>(i) == st.recommended ? "1" : "0") + "," + (o.cached ? "1" : "0") + "," +
           csv_num(o.wall_seconds_per_cycle()) + "\n";
  }
  io::write_atomic(st.dir / "accuracy.csv", csv);

  // The table as Markdown, with the findings.
  std::string md =
      "# What accuracy costs: " + one_line(st.scene_name) + "\n\n`ratchet bench accuracy " +
      one_line(st.scene_path) + "`: K = " + std::to_string(st.cycles) +
      " cycles of each setting from the prepared sample (after a hold of " + format("%g", st.hold) +
      " t_s at the loads of the start of cycling); errors against the reference " +
      ref_row(st).outcome.setting.label() +
      " (relative for γ_K, Δγ_K and ⟨|f_n|⟩, absolute for Φ_K, relative L2 over the shared contacts "
      "for the ratchet field Δξ). ● = on the Pareto front of cost against the error of γ_K.\n\n";
  md +=
      "| setting | CPU s/cycle | µs/step | γ_K | err γ_K | err Φ_K | err Δγ_K | err ⟨\\|f_n\\|⟩ | err Δξ "
      "(contacts) | front |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < st.rows.size(); ++i) {
    const Row& r = st.rows[i];
    const Outcome& o = r.outcome;
    const Errors& e = r.vs_reference;
    if (!o.ok) {
      md += "| " + o.setting.label() + " | failed: " + one_line(o.failure) + " | | | | | | | | |\n";
      continue;
    }
    md += "| " + o.setting.label() + " | " + num("%.2f", o.seconds_per_cycle()) + " | " +
          num("%.1f", o.us_per_step()) + " | " + num("%.5e", o.gamma_k()) + " | " + pct(e.gamma) + " | " +
          num("%.1e", e.phi) + " | " + pct(e.dgamma) + " | " + pct(e.fn) + " | " + pct(e.xi) + " (" +
          std::to_string(e.shared) + "/" + std::to_string(e.reference_n) + ") | " +
          (static_cast<int>(i) == st.reference ? "reference"
           : r.on_front                        ? "●"
                                               : "") +
          (static_cast<int>(i) == st.recommended ? " recommended" : "") + " |\n";
  }
  md += "\n";
  for (const std::string& f : findings(st)) md += "- " + f + "\n";
  io::write_atomic(st.dir / "accuracy.md", md);

  // The plot: drawn without the module's point labels (draw_labels places them); its CSV has them.
  const Figure f = make_figure(st);
  render::Plot bare = f.plot;
  for (render::Series& s : bare.series) s.labels.clear();
  render::Canvas canvas(1200, 900);
  canvas.begin();
  bare.draw(canvas, canvas.bounds());
  draw_labels(canvas, bare.layout(canvas, canvas.bounds()), f);
  render::write_png(st.dir / "pareto.png", canvas.end());
  render::write_plot_csv(st.dir / "pareto.csv", f.plot);
}

}  // namespace ratchet::app::accuracy
