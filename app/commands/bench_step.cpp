// `ratchet bench step`: what one step of the engine costs on the paper's 400-grain sample in its
// compressed state — µs per step, contact updates per second and the time per phase — for the
// full model and for variants without friction and without viscosity, with 1 and 2 threads, all
// in one run, in rounds that take turns, so that ratios are measured under the same machine load.
//
// Beside them, in every round, it measures what the machine offers two threads at that moment: its
// compute capacity (the contact kernel, overlap() over a fixed set of realistic pairs, on one
// thread and then the same work on each of two threads at once, nothing shared), and the time a
// cache line takes from one core to the other (an atomic flag passed back and forth). A step on two
// threads moves data between the cores at every phase; on a VM whose vCPUs the host places far
// apart, that transfer is several times a core's own cache latency and bounds the speed-up.
//
// The compressed state is prepared once by running the scene with its walls loaded (gravity on)
// and cached as a checkpoint beside the other outputs (out/bench/); later runs reuse it when the
// scene has not changed.
#include <omp.h>

#include <algorithm>
#include <atomic>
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
#include "ratchet/sim/geometry/pair_set.h"
#include "ratchet/sim/geometry/voronoi.h"
#include "ratchet/sim/protocol/protocol.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

struct StepBenchOptions {
  std::string scene = "assets/scenes/paper.toml";
  std::int64_t prepare_steps = 30000;
  std::int64_t steps = 2000;
  int rounds = 5;
  std::string cache = "out/bench";
};

World create_or_throw(const SceneDef& s) {
  Result<World> w = World::create(s);
  if (!w) throw std::runtime_error("bench step: " + w.error());
  return std::move(w).value();
}

/// The scene's grains and walls moved to where `w` has them, at rest: a compressed packing that a
/// variant scene (other effects) can start from.

// One variant at one thread count: its World, and what each round measured of it.
struct Config {
  const char* name;
  int threads;
  World world;
  std::vector<double> us;            // µs per step, per round
  std::vector<StepProfile> profile;  // per round
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// The capacity probe: realistic pairs (as `bench contacts` makes them) and a fixed amount of work on
// them per thread.
struct Probe {
  VoronoiSample sample;
  std::vector<GrainPair> pairs;

  static Probe make() {
    Result<VoronoiSample> made = make_voronoi_sample({20, 20, 1.0, 1});
    if (!made) throw std::runtime_error("bench step: " + made.error());
    Probe p{std::move(made).value(), {}};
    PairSetDef def;
    def.count = 1000;
    p.pairs = make_pair_set(p.sample, def);
    return p;
  }
  // Seconds for `reps` passes over the pairs on each of `threads` threads at once.
  double seconds(int threads, int reps) const {
    const auto t0 = std::chrono::steady_clock::now();
    double sink = 0.0;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
    for (int r = 0; r < reps; ++r)
      for (const GrainPair& q : pairs)
        sink += overlap(sample.grains[q.a], q.pa, sample.grains[q.b], q.pb).area;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!(sink > 0.0)) throw std::runtime_error("bench step: the capacity probe found no overlap");
    return s;
  }
  // Two threads' work over one thread's in the same time: 2 t(1 thread) / t(2 threads, each the same).
  double capacity(int reps) const {
    return 2.0 * seconds(1, reps) / seconds(2, reps);
  }
};

// Nanoseconds for a cache line to go from one core to the other: half the round trip of a flag that
// two threads hand back and forth `trips` times. 0 when the region got only one thread.
double core_to_core_ns(int trips) {
  alignas(64) std::atomic<int> flag{0};
  double ns = 0.0;
#pragma omp parallel num_threads(2)
  {
    if (omp_get_num_threads() == 2) {
      const int me = omp_get_thread_num();
#pragma omp barrier
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < trips; ++i) {
        while (flag.load(std::memory_order_acquire) != me) {
        }
        flag.store(1 - me, std::memory_order_release);
      }
      if (me == 0)
        ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / trips /
             2.0;
    }
  }
  return ns;
}

// The measured steps of every configuration in `rounds` parts, the configurations taking turns
// round by round: a slow moment of a shared machine then falls on all of them alike, and each
// ratio is taken between rounds run next to each other.
// Each round also probes the machine's two cores, into `capacity` and `transfer_ns`.
void measure(std::vector<Config>& configs, std::int64_t steps, int rounds, const Probe& probe,
             std::vector<double>& capacity, std::vector<double>& transfer_ns) {
  const std::int64_t per = std::max<std::int64_t>(1, steps / rounds);
  for (Config& c : configs)  // warm-up: caches, the neighbour list, the pairs proven apart
    if (!c.world.advance(std::max<std::int64_t>(1, steps / 10)))
      throw std::runtime_error("bench step: " + c.world.failure()->message);
  probe.capacity(2);  // warm-up: the second thread started, its caches filled
  for (int r = 0; r < rounds; ++r) {
    capacity.push_back(probe.capacity(8));         // about 1 ms for each thread count
    transfer_ns.push_back(core_to_core_ns(2000));  // 0.1-1 ms
    for (Config& c : configs) {
      c.world.reset_profile();
      const auto t0 = std::chrono::steady_clock::now();
      if (!c.world.advance(per)) throw std::runtime_error("bench step: " + c.world.failure()->message);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      c.us.push_back(seconds / static_cast<double>(per) * 1e6);
      c.profile.push_back(c.world.profile());
    }
  }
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

  std::vector<Config> configs;
  for (const Variant& v : variants)
    for (int threads : {1, 2}) {
      configs.push_back({v.name, threads, create_or_throw(v.scene), {}, {}});
      configs.back().world.set_threads(threads);
    }
  const Probe probe = Probe::make();
  std::vector<double> capacity, transfer_ns;
  measure(configs, o.steps, o.rounds, probe, capacity, transfer_ns);

  std::printf("\n%-13s %7s %9s %11s %11s %8s   %s\n", "variant", "threads", "us/step", "updates/s",
              "checks/s", "speedup", "phases (us/step): predict neighbours contacts walls integrate wait");
  StepProfile full_one;  // the full model on one thread, all rounds, for the pair counts below
  double full_updates_one = 0.0, full_speedup = 0.0;  // for the targets' verdict
  for (std::size_t k = 0; k < configs.size(); ++k) {
    const Config& c = configs[k];
    const Config& one = configs[k - k % 2];  // the same variant on one thread
    StepProfile sum;
    std::vector<double> ratio, phase[6];
    for (std::size_t r = 0; r < c.us.size(); ++r) {
      const StepProfile& p = c.profile[r];
      sum.steps += p.steps, sum.pair_checks += p.pair_checks, sum.contact_updates += p.contact_updates;
      sum.pairs_apart += p.pairs_apart, sum.wall_contacts += p.wall_contacts;
      ratio.push_back(one.us[r] / c.us[r]);
      const double per = 1e6 / static_cast<double>(std::max<std::int64_t>(p.steps, 1));
      const double ph[6] = {p.predict, p.neighbours, p.contacts, p.walls, p.integrate, p.waits};
      for (int q = 0; q < 6; ++q) phase[q].push_back(ph[q] * per);
    }
    if (k == 0) full_one = sum;
    if (k == 1) full_speedup = median(ratio);
    const double us = median(c.us);
    const double steps = static_cast<double>(std::max<std::int64_t>(sum.steps, 1));
    const double updates = static_cast<double>(sum.contact_updates) / steps / (us * 1e-6);
    const double checks = static_cast<double>(sum.pair_checks) / steps / (us * 1e-6);
    if (k == 0) full_updates_one = updates;
    std::printf("%-13s %7d %9.1f %10.2fM %10.2fM %7.2fx   %.1f %.1f %.1f %.1f %.1f %.1f\n", c.name, c.threads,
                us, updates / 1e6, checks / 1e6, median(ratio), median(phase[0]), median(phase[1]),
                median(phase[2]), median(phase[3]), median(phase[4]), median(phase[5]));
  }
  std::printf(
      "\nmedians of %d rounds of %lld steps each; the configurations take turns round by round, and the\n"
      "speed-up is the median of the ratios within a round\n",
      o.rounds, static_cast<long long>(std::max<std::int64_t>(1, o.steps / o.rounds)));
  const auto [cap_lo, cap_hi] = std::minmax_element(capacity.begin(), capacity.end());
  const auto [ns_lo, ns_hi] = std::minmax_element(transfer_ns.begin(), transfer_ns.end());
  std::printf(
      "\nthe two cores during the run (median of the rounds, and range):\n"
      "  compute capacity  %.2fx (%.2f-%.2fx): the contact kernel on two threads at once, against one\n"
      "  cache-line transfer between the cores  %.0f ns (%.0f-%.0f ns): a flag passed back and forth\n",
      median(capacity), *cap_lo, *cap_hi, median(transfer_ns), *ns_lo, *ns_hi);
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
      "of the neighbour list tested. phases: thread 0's own work; wait: its time at the step's two barriers\n"
      "(after the poses and before the force sums), where the other thread's share took longer.\n");
  std::printf(
      "\ntargets (issue 3), full model: one core >= 8 M updates/s: %s (%.2f M); two threads >= 1.7x: %s "
      "(%.2fx)\n",
      full_updates_one >= 8e6 ? "met" : "NOT met", full_updates_one / 1e6,
      full_speedup >= 1.7 ? "met" : "NOT met", full_speedup);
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
  cmd->add_option("--rounds", o->rounds,
                  "Parts the measured steps are split into; the configurations take turns part by part")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--cache", o->cache, "Directory for the cached compressed state")
      ->check(out_directory())
      ->capture_default_str();
  cmd->footer("Example: ratchet bench step --steps 2000");
  cmd->callback([o, &run] { run = [o] { return run_step_bench(*o); }; });
}

}  // namespace ratchet::app
