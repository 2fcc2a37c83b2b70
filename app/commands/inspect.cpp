// `ratchet inspect RUN_DIR (--contact I:J | --top K)`: the force-loop inspector (issue 6). For a
// tracked contact, or the K tracked contacts that ratchet most (largest net plastic slip per
// cycle), it writes the force loop (f_n, f_t) with the Coulomb lines and dots at t = 0, t0/2, …,
// and ξ(t), each with the CSV behind it, and prints a paragraph: how the contact slides (forward and
// back, or slip–stick, or not at all) and its net slip per cycle.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "io/text.h"
#include "ratchet/render/canvas.h"
#include "ratchet/render/plot.h"
#include "rundir/run_dir.h"

namespace ratchet::app {

namespace {

namespace fs = std::filesystem;
using namespace io::text;

struct InspectOptions {
  std::string dir;
  std::string contact;  ///< "I:J"
  int top = 0;
  std::string out;  ///< default RUN_DIR/inspect
};

struct Sample {
  double t_over_t0, fn, ft, xi;
  int cycle;
  bool sliding;
  bool formed;  ///< the contact's memory started again since the sample before (tracked.csv `formed`)
};

struct History {
  int i = 0, j = 0;
  std::vector<Sample> samples;
  /// net: the sum of ξ's changes between samples, but for those across a break of the contact
  /// (its memory, ξ, started again there: the change is memory lost, not slip).
  double net = 0.0, net_per_cycle = 0.0, forward = 0.0, back = 0.0, sliding_fraction = 0.0;
  int cycles = 0, breaks = 0;
};

std::vector<History> read_histories(const RunDir& run) {
  const CsvTable& t = run.table("tracked.csv");
  const std::size_t ci = t.col("i"), cj = t.col("j"), ct = t.col("t_over_t0"), cfn = t.col("fn"),
                    cft = t.col("ft"), cxi = t.col("xi"), cc = t.col("cycle"), cs = t.col("sliding");
  const bool has_formed = t.has("formed");  // absent in runs of older versions
  const std::size_t cf = has_formed ? t.col("formed") : 0;
  std::vector<History> out;
  for (std::size_t r = 0; r < t.size(); ++r) {
    const int i = static_cast<int>(t.num(r, ci)), j = static_cast<int>(t.num(r, cj));
    auto it = std::find_if(out.begin(), out.end(), [&](const History& h) { return h.i == i && h.j == j; });
    if (it == out.end()) out.push_back({i, j, {}}), it = out.end() - 1;
    it->samples.push_back({t.num(r, ct), t.num(r, cfn), t.num(r, cft), t.num(r, cxi),
                           static_cast<int>(t.num(r, cc)), t.text(r, cs) == "1",
                           has_formed && t.text(r, cf) == "1"});
  }
  for (History& h : out) {
    const Sample &a = h.samples.front(), &b = h.samples.back();
    h.cycles = std::max(1, static_cast<int>(std::floor((b.t_over_t0 - a.t_over_t0) / 2.0 + 1e-9)));
    int sliding = 0;
    for (std::size_t k = 1; k < h.samples.size(); ++k) {
      sliding += h.samples[k].sliding;
      if (h.samples[k].formed) {
        ++h.breaks;
        continue;
      }
      const double d = h.samples[k].xi - h.samples[k - 1].xi;
      (d > 0 ? h.forward : h.back) += std::abs(d);
      h.net += d;
    }
    h.net_per_cycle = h.net / ((b.t_over_t0 - a.t_over_t0) / 2.0);
    h.sliding_fraction =
        h.samples.size() > 1 ? static_cast<double>(sliding) / static_cast<double>(h.samples.size() - 1) : 0.0;
  }
  return out;
}

/// The paragraph: how the contact slides and what it accumulates.
std::string summary(const History& h, double t0) {
  const double total = h.forward + h.back;
  std::string mode;
  if (total == 0.0 || h.sliding_fraction == 0.0) {
    mode = "never reached the Coulomb limit: it sticks, and its plastic slip does not change";
  } else if (std::min(h.forward, h.back) > 0.1 * total) {
    mode = "slides forward and back: in " + format("%.0f", 100.0 * h.sliding_fraction) +
           " % of the samples it is at the Coulomb limit, with " + format("%.3g", h.forward) +
           " l of forward and " + format("%.3g", h.back) + " l of backward slip";
  } else {
    const bool fwd = h.forward >= h.back;
    mode = std::string("slides in one direction (") + (fwd ? "forward" : "backward") +
           ") and sticks in between (slip-stick): at the Coulomb limit in " +
           format("%.0f", 100.0 * h.sliding_fraction) + " % of the samples, " +
           format("%.3g", std::max(h.forward, h.back)) + " l of " + (fwd ? "forward" : "backward") +
           " slip against " + format("%.3g", std::min(h.forward, h.back)) + " l " +
           (fwd ? "backward" : "forward");
  }
  const Sample &a = h.samples.front(), &b = h.samples.back();
  return "Contact " + std::to_string(h.i) + ":" + std::to_string(h.j) +
         ", followed from t = " + format("%.3g", a.t_over_t0) + " t0 to " + format("%.3g", b.t_over_t0) +
         " t0 (" + std::to_string(h.samples.size()) + " samples, t0 = " + format("%g", t0) + " t_s), " +
         mode +
         (h.breaks > 0 ? "; it opened and closed again " + std::to_string(h.breaks) +
                             (h.breaks == 1 ? " time" : " times") + ", its slip counted while closed"
                       : std::string()) +
         ". Its net plastic slip is " + format("%.3e", h.net) + " l, " + format("%.3e", h.net_per_cycle) +
         " l per cycle" +
         (std::abs(h.net_per_cycle) > 0.0 && std::min(h.forward, h.back) > 0.1 * total
              ? ": it ratchets (forward and back slips that do not cancel)."
              : ".");
}

void write_contact(const History& h, double mu, const fs::path& out, render::Canvas& canvas) {
  const std::string base = "contact-" + std::to_string(h.i) + "-" + std::to_string(h.j);
  render::Plot loop;
  loop.title = "Force loop of contact " + std::to_string(h.i) + ":" + std::to_string(h.j);
  loop.x.label = "normal force f_n (k_n l)";
  loop.y.label = "tangential force f_t (k_n l)";
  std::vector<double> fn, ft, dx, dy, t, xi;
  std::vector<std::string> labels;
  double next_dot = std::ceil(h.samples.front().t_over_t0 * 2.0 - 1e-9) / 2.0 + 0.0;  // + 0.0: no "-0"
  for (const Sample& s : h.samples) {
    fn.push_back(s.fn), ft.push_back(s.ft), t.push_back(s.t_over_t0), xi.push_back(s.xi);
    if (s.t_over_t0 >= next_dot - 1e-9 && dx.size() < 40) {
      dx.push_back(s.fn), dy.push_back(s.ft), labels.push_back(format("%g", next_dot) + " t0");
      next_dot += 0.5;
    }
  }
  loop.line("(f_n, f_t)", fn, ft).width = 1.5;
  loop.markers("t = 0, t0/2, t0, ...", dx, dy).labels = labels;
  const double fmax = *std::max_element(fn.begin(), fn.end());
  if (std::isfinite(mu) && fmax > 0.0) {
    loop.through(0.0, 0.0, fmax, mu * fmax, "|f_t| = μ f_n").ray = true;  // from the cone's apex
    loop.through(0.0, 0.0, fmax, -mu * fmax).ray = true;
  }
  render::write_plot(out / (base + "-loop.png"), canvas, loop);
  render::Plot x;
  x.title = "Plastic slip of contact " + std::to_string(h.i) + ":" + std::to_string(h.j);
  x.x.label = "t / t0";
  x.y.label = "plastic slip ξ (l)";
  x.line("ξ(t)", t, xi);
  render::write_plot(out / (base + "-xi.png"), canvas, x);
}

int run_inspect(const InspectOptions& o) {
  if (o.contact.empty() == (o.top == 0)) throw UsageError("inspect: give either --contact I:J or --top K");
  const RunDir run(o.dir);
  run.warn_if_unfinished("inspect");
  if (!run.has("tracked.csv"))
    throw UsageError(o.dir + ": no tracked.csv: the run tracked no contacts ([output] track or track_auto)");
  std::vector<History> all = read_histories(run);
  if (all.empty())
    throw UsageError(o.dir +
                     ": tracked.csv has no samples (the run tracked no contact, or had not reached its "
                     "cycles)");
  std::vector<History> chosen;
  if (!o.contact.empty()) {
    int i = -1, j = -1, used = 0;
    char colon = 0;
    if (std::sscanf(o.contact.c_str(), "%d%c%d%n", &i, &colon, &j, &used) != 3 || colon != ':' || i < 0 ||
        j < 0 || static_cast<std::size_t>(used) != o.contact.size())
      throw UsageError("--contact: \"" + o.contact + "\" is not I:J (two grain ids)");
    if (i > j) std::swap(i, j);
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const History& h) { return h.i == i && h.j == j; });
    if (it == all.end()) {
      std::string tracked;
      for (const History& h : all)
        tracked += (tracked.empty() ? "" : ", ") + std::to_string(h.i) + ":" + std::to_string(h.j);
      throw UsageError("--contact " + o.contact + ": not tracked in " + o.dir + " (tracked: " + tracked +
                       ")");
    }
    chosen.push_back(*it);
  } else {
    std::sort(all.begin(), all.end(), [](const History& a, const History& b) {
      return std::abs(a.net_per_cycle) > std::abs(b.net_per_cycle);
    });
    chosen.assign(all.begin(),
                  all.begin() + std::min<std::size_t>(all.size(), static_cast<std::size_t>(o.top)));
    if (static_cast<std::size_t>(o.top) > all.size())
      std::printf("(--top %d: the run tracked %zu contact%s, all shown)\n\n", o.top, all.size(),
                  all.size() == 1 ? "" : "s");
  }
  const fs::path out = o.out.empty() ? run.dir() / "inspect" : fs::path(o.out);
  fs::create_directories(out);
  render::Canvas canvas(1000, 750);
  for (const History& h : chosen) {
    write_contact(h, run.mu(), out, canvas);
    std::printf("%s\n  wrote %s/contact-%d-%d-{loop,xi}.{png,csv}\n\n", summary(h, run.t0()).c_str(),
                out.c_str(), h.i, h.j);
  }
  return 0;
}

}  // namespace

void add_inspect_command(CLI::App& app, Runner& run) {
  auto o = std::make_shared<InspectOptions>();
  CLI::App* sub =
      app.add_subcommand("inspect", "The force loop and plastic slip of tracked contacts of a run");
  sub->add_option("dir", o->dir, "run directory (its tracked.csv)")->required();
  sub->add_option("--contact", o->contact, "a tracked contact, as I:J (grain ids)");
  sub->add_option("--top", o->top, "the K tracked contacts with the largest net slip per cycle")
      ->check(CLI::Range(1, 100000));
  sub->add_option("-o,--out", o->out, "output directory (default: RUN_DIR/inspect)")->check(non_empty_path());
  sub->footer(
      "Example: ratchet inspect out/paper --top 2\n"
      "Writes contact-I-J-loop.png (force loop with the Coulomb lines and dots at t = 0, t0/2, ...) and\n"
      "contact-I-J-xi.png, each with its CSV, and prints how each contact slides and its net slip per "
      "cycle.");
  sub->callback([o, &run] { run = [o] { return run_inspect(*o); }; });
}

}  // namespace ratchet::app
