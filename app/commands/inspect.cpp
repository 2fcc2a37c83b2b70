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
#include "commands/tracked.h"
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

/// The paragraph: how the contact slides and what it accumulates.
std::string summary(const TrackedHistory& h, double t0) {
  const SlipTally& s = h.all;
  std::string mode;
  switch (slip_mode(s)) {
    case SlipMode::kSticks:
      mode = "never reached the Coulomb limit: it sticks, and its plastic slip does not change";
      break;
    case SlipMode::kForwardBack:
      mode = "slides forward and back: in " + format("%.0f", 100.0 * s.sliding_fraction) +
             " % of the samples it is at the Coulomb limit, with " + format("%.3g", s.forward) +
             " l of forward and " + format("%.3g", s.back) + " l of backward slip";
      break;
    case SlipMode::kSlipStick: {
      const bool fwd = s.forward >= s.back;
      mode = std::string("slides in one direction (") + (fwd ? "forward" : "backward") +
             ") and sticks in between (slip-stick): at the Coulomb limit in " +
             format("%.0f", 100.0 * s.sliding_fraction) + " % of the samples, " +
             format("%.3g", std::max(s.forward, s.back)) + " l of " + (fwd ? "forward" : "backward") +
             " slip against " + format("%.3g", std::min(s.forward, s.back)) + " l " +
             (fwd ? "backward" : "forward");
      break;
    }
  }
  const TrackedSample &a = h.samples.front(), &b = h.samples.back();
  return "Contact " + std::to_string(h.i) + ":" + std::to_string(h.j) +
         ", followed from t = " + format("%.3g", a.t_over_t0) + " t0 to " + format("%.3g", b.t_over_t0) +
         " t0 (" + std::to_string(h.samples.size()) + " samples, t0 = " + format("%g", t0) + " t_s), " +
         mode +
         (s.breaks > 0 ? "; it opened and closed again " + std::to_string(s.breaks) +
                             (s.breaks == 1 ? " time" : " times") + ", its slip counted while closed"
                       : std::string()) +
         ". Its net plastic slip is " + format("%.3e", s.net) + " l, " + format("%.3e", h.net_per_cycle) +
         " l per cycle" +
         (std::abs(h.net_per_cycle) > 0.0 && slip_mode(s) == SlipMode::kForwardBack
              ? ": it ratchets (forward and back slips that do not cancel)."
              : ".");
}

void write_contact(const TrackedHistory& h, double mu, const fs::path& out, render::Canvas& canvas) {
  const std::string base = "contact-" + std::to_string(h.i) + "-" + std::to_string(h.j);
  render::Plot loop;
  loop.title = "Force loop of contact " + std::to_string(h.i) + ":" + std::to_string(h.j);
  loop.x.label = "normal force f_n (k_n l)";
  loop.y.label = "tangential force f_t (k_n l)";
  std::vector<double> fn, ft, dx, dy, t, xi;
  std::vector<std::string> labels;
  double next_dot = std::ceil(h.samples.front().t_over_t0 * 2.0 - 1e-9) / 2.0 + 0.0;  // + 0.0: no "-0"
  for (const TrackedSample& s : h.samples) {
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
  if (!run.scene().protocol)
    throw UsageError(o.dir +
                     ": a run without a [protocol] tracks no contacts (track and track_auto need one); "
                     "its contacts.csv holds every contact at its cadence");
  if (!run.has("tracked.csv"))
    throw UsageError(o.dir + ": no tracked.csv: the run tracked no contacts ([output] track or track_auto)");
  std::vector<TrackedHistory> all = read_tracked(run);
  if (all.empty())
    throw UsageError(o.dir +
                     ": tracked.csv has no samples (the run tracked no contact, or had not reached its "
                     "cycles)");
  std::vector<TrackedHistory> chosen;
  if (!o.contact.empty()) {
    int i = -1, j = -1, used = 0;
    char colon = 0;
    if (std::sscanf(o.contact.c_str(), "%d%c%d%n", &i, &colon, &j, &used) != 3 || colon != ':' || i < 0 ||
        j < 0 || static_cast<std::size_t>(used) != o.contact.size())
      throw UsageError("--contact: \"" + o.contact + "\" is not I:J (two grain ids)");
    if (i > j) std::swap(i, j);
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const TrackedHistory& h) { return h.i == i && h.j == j; });
    if (it == all.end()) {
      std::string tracked;
      for (const TrackedHistory& h : all)
        tracked += (tracked.empty() ? "" : ", ") + std::to_string(h.i) + ":" + std::to_string(h.j);
      throw UsageError("--contact " + o.contact + ": not tracked in " + o.dir + " (tracked: " + tracked +
                       ")");
    }
    chosen.push_back(*it);
  } else {
    std::sort(all.begin(), all.end(), [](const TrackedHistory& a, const TrackedHistory& b) {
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
  for (const TrackedHistory& h : chosen) {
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
  sub->add_option("-o,--out", o->out, "output directory (default: RUN_DIR/inspect)")->check(out_directory());
  sub->footer(
      "Example: ratchet inspect out/paper --top 2\n"
      "Writes contact-I-J-loop.png (force loop with the Coulomb lines and dots at t = 0, t0/2, ...) and\n"
      "contact-I-J-xi.png, each with its CSV, and prints how each contact slides and its net slip per "
      "cycle.");
  sub->callback([o, &run] { run = [o] { return run_inspect(*o); }; });
}

}  // namespace ratchet::app
