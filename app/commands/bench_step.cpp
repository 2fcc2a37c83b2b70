// `ratchet bench step`: what one step of the engine costs on the paper's 400-grain sample in its
// compressed state — µs per step, contact updates per second and the time per phase — for the
// full model and for variants without friction and without viscosity, with 1 and 2 threads, all
// in one run so that ratios are measured under the same machine load.
//
// The compressed state is prepared once by running the scene with its walls loaded (gravity on)
// and cached as a checkpoint beside the other outputs (out/bench/); later runs reuse it when the
// scene has not changed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/prepared_state.h"
#include "io/atomic_file.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/protocol/protocol.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

struct StepBenchOptions {
  std::string scene = "assets/scenes/paper.toml";
  std::int64_t prepare_steps = 30000;
  std::int64_t steps = 2000;
  std::string cache = "out/bench";
};

World create_or_throw(const SceneDef& s) {
  Result<World> w = World::create(s);
  if (!w) throw std::runtime_error("bench step: " + w.error());
  return std::move(w).value();
}

/// The scene's grains and walls moved to where `w` has them, at rest: a compressed packing that a
/// variant scene (other effects) can start from.

struct Measured {
  double us_per_step = 0.0;
  double updates_per_s = 0.0;  // grain–grain contact updates (overlapping pairs) per second
  double checks_per_s = 0.0;   // candidate pairs tested per second
  StepProfile profile;
  double contacts = 0.0;  // mean active contacts
};

Measured measure(const SceneDef& s, int threads, std::int64_t steps) {
  World w = create_or_throw(s);
  w.set_threads(threads);
  if (!w.advance(steps / 10)) throw std::runtime_error("bench step: " + w.failure()->message);  // warm-up
  w.reset_profile();
  const auto t0 = std::chrono::steady_clock::now();
  if (!w.advance(steps)) throw std::runtime_error("bench step: " + w.failure()->message);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Measured m;
  m.profile = w.profile();
  m.us_per_step = seconds / static_cast<double>(steps) * 1e6;
  m.updates_per_s = static_cast<double>(m.profile.contact_updates) / seconds;
  m.checks_per_s = static_cast<double>(m.profile.pair_checks) / seconds;
  m.contacts = static_cast<double>(m.profile.contact_updates) / static_cast<double>(steps);
  return m;
}

int run_step_bench(const StepBenchOptions& o) {
  const SceneFile file = load_scene_file(o.scene);
  SceneDef scene = file.scene;

  // The compressed state: from the cache if it was written from this scene, otherwise prepared.
  const World prepared = prepared_state(file, o.prepare_steps, o.cache);
  const SceneDef full = at_state_of(prepared, scene);
  const int z_contacts = prepared.contact_count();
  std::printf("state: %d grains, %d grain-grain contacts (Z = %.2f), kinetic energy %.3g\n",
              prepared.grain_count(), z_contacts, 2.0 * z_contacts / prepared.grain_count(),
              prepared.kinetic_energy());

  struct Variant {
    const char* name;
    SceneDef scene;
  };
  std::vector<Variant> variants{{"full model", full}, {"frictionless", full}, {"undamped", full}};
  variants[1].scene.friction.reset();
  for (auto& w : variants[1].scene.walls)
    if (w) w->friction = 0.0;
  variants[2].scene.viscosity.reset();

  std::printf("\n%-13s %7s %9s %11s %11s %8s   %s\n", "variant", "threads", "us/step", "updates/s",
              "checks/s", "speedup", "phases (us/step): predict neighbours contacts walls integrate");
  StepProfile full_one;  // the full model on one thread, for the pair counts below
  for (const Variant& v : variants) {
    double one = 0.0;
    for (int threads : {1, 2}) {
      const Measured m = measure(v.scene, threads, o.steps);
      if (threads == 1) one = m.us_per_step;
      if (threads == 1 && &v == &variants[0]) full_one = m.profile;
      const double per = 1e6 / static_cast<double>(m.profile.steps);
      std::printf("%-13s %7d %9.1f %10.2fM %10.2fM %7.2fx   %.1f %.1f %.1f %.1f %.1f\n", v.name, threads,
                  m.us_per_step, m.updates_per_s / 1e6, m.checks_per_s / 1e6, one / m.us_per_step,
                  m.profile.predict * per, m.profile.neighbours * per, m.profile.contacts * per,
                  m.profile.walls * per, m.profile.integrate * per);
    }
  }
  const double steps = static_cast<double>(std::max<std::int64_t>(full_one.steps, 1));
  std::printf(
      "\nfull model, per step: %.0f candidate pairs, %.0f of them skipped as proven apart (no overlap "
      "computed),\n  %.0f overlapping; %.0f grain-wall contacts; overlap path: %s\n",
      static_cast<double>(full_one.pair_checks) / steps, static_cast<double>(full_one.pairs_apart) / steps,
      static_cast<double>(full_one.contact_updates) / steps,
      static_cast<double>(full_one.wall_contacts) / steps, overlap_path());
  std::printf(
      "\nupdates/s: overlapping grain-grain pairs whose force and memory were updated; checks/s: candidate "
      "pairs\n"
      "of the neighbour list tested. Targets (issue 3): >= 8 M updates/s on one core, >= 1.7x with two "
      "threads.\n");
  return 0;
}

}  // namespace

void add_bench_step_command(CLI::App& bench, Runner& run) {
  auto o = std::make_shared<StepBenchOptions>();
  CLI::App* cmd =
      bench.add_subcommand("step", "Cost of one engine step on the compressed paper sample, per phase");
  cmd->add_option("--scene", o->scene, "Scene to benchmark (its grains, walls and effects)")
      ->capture_default_str();
  cmd->add_option(
         "--prepare-steps", o->prepare_steps,
         "Steps that compress the sample before measuring (a scene with a [protocol] runs its stages "
         "before cycling instead)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{10000000}));
  cmd->add_option("--steps", o->steps, "Measured steps per variant and thread count")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{10}, std::int64_t{100000000}));
  cmd->add_option("--cache", o->cache, "Directory for the cached compressed state")->capture_default_str();
  cmd->footer("Example: ratchet bench step --steps 2000");
  cmd->callback([o, &run] { run = [o] { return run_step_bench(*o); }; });
}

}  // namespace ratchet::app
