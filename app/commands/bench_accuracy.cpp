// `ratchet bench accuracy SCENE` (issue 7): what accuracy costs. Sweeps the time step (both
// integrators), the loading half-period t0 and the neighbour-list skin from one prepared sample,
// times K cycles of each and compares them with a converged reference run; writes the table
// (accuracy.csv, accuracy.md), the log–log plot of error against cost with the Pareto front
// (pareto.png and its CSV) and prints the cheapest setting within a tolerance. The study itself is
// commands/accuracy/study.h.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands/accuracy/study.h"
#include "commands/commands.h"

namespace ratchet::app {

namespace {

struct AccuracyCli {
  accuracy::Options o;
  std::string tolerance = "1%";
  std::vector<std::string> integrators;
  double dt_sweep_t0 = 0.0;
};

int run_accuracy(AccuracyCli& c) {
  c.o.tolerance = accuracy::parse_tolerance(c.tolerance);
  warn_if_oversubscribed(c.o.threads);
  for (const std::string& k : c.integrators) {
    if (k == "gear5")
      c.o.integrators.push_back(IntegratorKind::kGear5);
    else if (k == "verlet")
      c.o.integrators.push_back(IntegratorKind::kVerlet);
    else
      throw UsageError("--integrators: expected gear5 and/or verlet, got '" + k + "'");
  }
  if (c.dt_sweep_t0 > 0.0) c.o.dt_sweep_t0 = c.dt_sweep_t0;
  const accuracy::Study study = accuracy::run_study(c.o, stdout);
  accuracy::write_report(study);
  std::printf("%s", accuracy::summary(study).c_str());
  std::printf("\nwrote %s, %s and %s (+ its .csv)\n", (study.dir / "accuracy.csv").c_str(),
              (study.dir / "accuracy.md").c_str(), (study.dir / "pareto.png").c_str());
  int failed = 0;
  for (const accuracy::Row& r : study.rows) failed += !r.outcome.ok;
  if (failed > 0)
    std::printf("%d setting%s failed (numerical failure, see the table); they are left out of the front\n",
                failed, failed == 1 ? "" : "s");
  return 0;
}

}  // namespace

void add_bench_accuracy_command(CLI::App& bench, Runner& run) {
  auto c = std::make_shared<AccuracyCli>();
  CLI::App* cmd = bench.add_subcommand("accuracy",
                                       "What accuracy costs: dt, integrator, t0 and skin against a converged "
                                       "reference, with the Pareto front");
  cmd->add_option("scene", c->o.scene, "scene with a [protocol] that has a cycling stage")->required();
  cmd->add_option("-o,--out", c->o.out, "output directory (default: out/accuracy/<scene file stem>)")
      ->check(out_directory());
  cmd->add_option("--cycles", c->o.cycles, "K: load cycles per setting")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--hold", c->o.hold,
                  "t_s at the loads of the start of cycling before the cycles (rebuilds the contact memory)")
      ->capture_default_str()
      ->check(non_negative_number());
  cmd->add_option("--tolerance", c->tolerance,
                  "tolerance on the relative error of gamma_K for the recommendation (1% or 0.01)")
      ->capture_default_str();
  cmd->add_option("--dt", c->o.dts, "time steps, t_s (default 0.1,0.05,0.025,0.0125,0.00625 and the scene's)")
      ->delimiter(',');
  cmd->add_option("--t0", c->o.t0s, "loading half-periods t0, t_s (default: the scene's x 1/8, 1/4, 1/2, 1)")
      ->delimiter(',');
  cmd->add_option("--skin", c->o.skins, "neighbour-list skins, l (default 0.02,0.1,0.3 and the scene's)")
      ->delimiter(',');
  cmd->add_option("--integrators", c->integrators, "gear5 and/or verlet (default both)")->delimiter(',');
  cmd->add_option("--dt-sweep-t0", c->dt_sweep_t0,
                  "t0 of the dt and skin sweeps, t_s (default: the smallest t0)")
      ->check(positive_number());
  cmd->add_flag("--quick", c->o.quick,
                "a small grid: dt 0.1,0.05,0.025; t0 x 1/2, 1; skin 0.02 and the scene's");
  cmd->add_flag("--verify-reference", c->o.verify_reference,
                "one more run at half the reference's dt: is the reference the most accurate point?");
  cmd->add_option("--threads", c->o.threads, "threads of each run (results are the same for any count)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->footer(
      "Example: ratchet bench accuracy assets/scenes/paper_small.toml --cycles 2 --tolerance 1%\n"
      "The sample is prepared once (the scene's stages before cycling, cached as DIR/prepared.bin); every "
      "setting\n"
      "then cycles from it, starting at rest without contact memory. Each setting's result is cached in\n"
      "DIR/settings/, so a second invocation reuses them (and an interrupted one resumes).");
  cmd->callback([c, &run] { run = [c] { return run_accuracy(*c); }; });
}

}  // namespace ratchet::app
