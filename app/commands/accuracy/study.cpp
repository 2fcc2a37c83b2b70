// The accuracy study (commands/accuracy/study.h): the grid, one run per setting, the cache, the
// errors, the Pareto front.
//
// [SECTION] index
//   settings and errors   Setting::id/label, compare, parse_tolerance
//   grid                  make_grid
//   prepared sample       prepare: the scene's stages before cycling, once, cached
//   one setting           run_setting: K cycles from the prepared sample, timed and measured
//   cache                 one small text file per setting in DIR/settings/
//   study                 run_study
//   helpers               pareto_front, successive_orders
#include "commands/accuracy/study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "commands/commands.h"
#include "commands/state_check.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "ratchet/sim/frame.h"
#include "ratchet/sim/measure/packing.h"
#include "ratchet/sim/measure/strain.h"
#include "ratchet/sim/protocol/protocol.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app::accuracy {

namespace fs = std::filesystem;
using namespace io::text;

// [SECTION] settings and errors

const char* integrator_name(IntegratorKind kind) {
  return kind == IntegratorKind::kGear5 ? "Gear-5" : "Verlet";
}
const char* integrator_key(IntegratorKind kind) {
  return kind == IntegratorKind::kGear5 ? "gear5" : "verlet";
}

std::string Setting::id() const {
  return std::string(integrator_key(integrator)) + "_dt" + format("%.10g", dt) + "_t0" + format("%.10g", t0) +
         "_skin" + format("%.10g", skin);
}

std::string Setting::label() const {
  return std::string(integrator_name(integrator)) + " dt=" + format("%g", dt) + " t0=" + format("%g", t0) +
         " skin=" + format("%g", skin);
}

namespace {
double relative(double x, double ref) {
  if (!std::isfinite(x) || !std::isfinite(ref)) return kNaN;
  if (ref == 0.0) return x == 0.0 ? 0.0 : kNaN;
  return std::abs(x - ref) / std::abs(ref);
}
}  // namespace

Errors compare(const Outcome& o, const Outcome& r) {
  Errors e;
  if (!o.ok || !r.ok) return e;
  e.gamma = relative(o.gamma_k(), r.gamma_k());
  e.phi = std::abs(o.phi - r.phi);
  e.dgamma = relative(o.dgamma(), r.dgamma());
  e.fn = relative(o.mean_fn, r.mean_fn);
  // The ratchet field: both lists are sorted by key; the contacts present in both.
  double diff2 = 0.0, ref2 = 0.0;
  auto a = o.dxi.begin();
  for (const auto& [key, value] : r.dxi) {
    while (a != o.dxi.end() && a->first < key) ++a;
    if (a == o.dxi.end() || a->first != key) continue;
    diff2 += (a->second - value) * (a->second - value);
    ref2 += value * value;
    ++e.shared;
  }
  e.reference_n = static_cast<int>(r.dxi.size());
  if (e.shared > 0 && ref2 > 0.0)
    e.xi = std::sqrt(diff2 / ref2);
  else if (e.shared > 0 && diff2 == 0.0)
    e.xi = 0.0;
  return e;
}

double parse_tolerance(const std::string& text) {
  std::string t;
  for (const char c : text)
    if (c != ' ') t += c;
  bool percent = false;
  if (!t.empty() && t.back() == '%') percent = true, t.pop_back();
  char* end = nullptr;
  const double v = t.empty() ? kNaN : std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v) || v <= 0.0)
    throw UsageError("--tolerance: expected a positive number or percentage (e.g. 1% or 0.01), got '" + text +
                     "'");
  const double tol = percent ? v / 100.0 : v;
  // A relative error of 100 % or more bounds nothing: "5" was surely meant as 5 %.
  if (tol >= 1.0)
    throw UsageError("--tolerance: '" + text + "' is " + format("%g", 100.0 * tol) +
                     " %, which bounds nothing; give it below 100 % (e.g. 5% or 0.05)");
  return tol;
}

// [SECTION] grid

namespace {

/// Is 2 t0 a whole number of steps of dt (the protocol's requirement)?
bool whole_cycle(double t0, double dt) {
  const double n = 2.0 * t0 / dt;
  return std::abs(n - std::round(n)) <= 1e-9 * n && n >= 1.0;
}

void add_unique(std::vector<Setting>& v, const Setting& s) {
  if (std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
}

std::vector<double> sorted_unique(std::vector<double> v, bool decreasing) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  if (decreasing) std::reverse(v.begin(), v.end());
  return v;
}

}  // namespace

Grid make_grid(const SceneDef& scene, double scene_t0, const Options& o) {
  Grid g;
  g.base = Setting{scene.integrator, scene.dt, scene_t0, scene.skin};
  // Defaults [choice]: five halvings from t_s/10 (paper_small's step, stable with Gear-5), t0 up to
  // the scene's by factors of two (500 … 4000 for the paper: the reference is at the scene's t0, and
  // a longer one would double the cost of the whole study), the skin from tight to loose.
  if (o.dts.empty()) {
    g.dts = o.quick ? std::vector<double>{0.1, 0.05, 0.025}
                    : std::vector<double>{0.1, 0.05, 0.025, 0.0125, 0.00625};
    g.dts.push_back(scene.dt);
  } else {
    g.dts = o.dts;
  }
  if (o.t0s.empty()) {
    g.t0s = o.quick ? std::vector<double>{0.5 * scene_t0, scene_t0}
                    : std::vector<double>{0.125 * scene_t0, 0.25 * scene_t0, 0.5 * scene_t0, scene_t0};
  } else {
    g.t0s = o.t0s;
  }
  if (o.skins.empty()) {
    g.skins = o.quick ? std::vector<double>{0.02} : std::vector<double>{0.02, 0.1, 0.3};
    g.skins.push_back(scene.skin);
  } else {
    g.skins = o.skins;
  }
  g.integrators = o.integrators.empty()
                      ? std::vector<IntegratorKind>{IntegratorKind::kGear5, IntegratorKind::kVerlet}
                      : o.integrators;
  for (const double v : g.dts)
    if (!(v > 0.0) || !std::isfinite(v))
      throw UsageError("--dt: every time step must be a finite number > 0, got " + format("%g", v));
  for (const double v : g.t0s)
    if (!(v > 0.0) || !std::isfinite(v))
      throw UsageError("--t0: every t0 must be a finite number > 0, got " + format("%g", v));
  for (const double v : g.skins)
    if (!(v >= 0.0) || !std::isfinite(v))
      throw UsageError("--skin: every skin must be a finite number >= 0, got " + format("%g", v));
  g.dts = sorted_unique(g.dts, true);
  g.t0s = sorted_unique(g.t0s, false);
  g.skins = sorted_unique(g.skins, false);
  g.dt_sweep_t0 = o.dt_sweep_t0.value_or(g.t0s.front());
  if (!(g.dt_sweep_t0 > 0.0)) throw UsageError("--dt-sweep-t0: must be > 0");

  const double dt_min = g.dts.back(), t0_max = std::max(g.t0s.back(), g.dt_sweep_t0);
  g.reference = Setting{IntegratorKind::kGear5, dt_min, t0_max, scene.skin};
  g.dt_reference = Setting{IntegratorKind::kGear5, dt_min, g.dt_sweep_t0, scene.skin};
  if (o.verify_reference) g.verify = Setting{IntegratorKind::kGear5, 0.5 * dt_min, t0_max, scene.skin};

  add_unique(g.settings, g.reference);
  add_unique(g.settings, g.dt_reference);
  for (const IntegratorKind k : g.integrators)
    for (const double dt : g.dts) add_unique(g.settings, Setting{k, dt, g.dt_sweep_t0, scene.skin});
  for (const double t0 : g.t0s) add_unique(g.settings, Setting{scene.integrator, scene.dt, t0, scene.skin});
  for (const double skin : g.skins)
    add_unique(g.settings, Setting{scene.integrator, scene.dt, g.dt_sweep_t0, skin});

  std::vector<Setting> all = g.settings;
  if (g.verify) all.push_back(*g.verify);
  for (const Setting& s : all)
    if (!whole_cycle(s.t0, s.dt))
      throw UsageError("a cycle of 2 t0 = " + format("%g", 2.0 * s.t0) +
                       " t_s is not a whole number of steps of dt = " + format("%g", s.dt) +
                       " (choose t0 and dt so that 2 t0 / dt is an integer)");
  return g;
}

// [SECTION] prepared sample

namespace {

/// This process's CPU time, every thread (unit: s).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

World create_or_throw(const SceneDef& s, const char* what) {
  Result<World> w = World::create(s);
  if (!w) throw std::runtime_error(std::string("bench accuracy: ") + what + ": " + w.error());
  return std::move(w).value();
}

/// Bumped when what a setting's run measures changes, so that older cached outcomes are not reused.
constexpr int kStudyFormat = 2;

#ifndef RATCHET_VERSION
#define RATCHET_VERSION "unknown"
#endif

struct Prepared {
  World world;
  std::string bytes;
  double seconds = 0.0;  // 0: from the cache
};

/// The scene's stages before its first cycling stage, at the scene's own dt and integrator: from
/// DIR/prepared.bin if it was written from this scene text and Ratchet version, and this build
/// steps it as the one that wrote it did (state_check_line), else run and cached.
Prepared prepare(const SceneFile& file, const fs::path& dir, int threads, std::FILE* log) {
  const fs::path bin = dir / "prepared.bin", key_file = dir / "prepared.key";
  auto key = [&](const std::string& bytes) {
    return "scene " + hex(fnv1a(file.text)) + " version " RATCHET_VERSION "\n" +
           state_check_line(file.scene,
                            std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                                          bytes.size()));
  };
  World w = create_or_throw(file.scene, "the scene");
  std::error_code ec;
  if (fs::exists(bin, ec) && fs::exists(key_file, ec)) {
    std::string bytes = io::read_file(bin);
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
    if (io::read_file(key_file) == key(bytes) &&
        w.restore_state(std::span<const std::uint8_t>(p, bytes.size())).ok()) {
      std::fprintf(log, "prepared sample: %s (cached)\n", bin.c_str());
      return Prepared{std::move(w), std::move(bytes), 0.0};
    }
    w = create_or_throw(file.scene, "the scene");
  }
  std::fprintf(log, "preparing the sample: the stages of %s before cycling, dt = %g, %s (cached in %s) ...\n",
               file.path.c_str(), file.scene.dt, integrator_name(file.scene.integrator), bin.c_str());
  std::fflush(log);
  w.set_threads(threads);
  const auto start = std::chrono::steady_clock::now();
  Result<Protocol> made = Protocol::create(*file.protocol, file.scene);
  if (!made) throw UsageError(file.path + ": " + made.error());
  Protocol protocol = std::move(made).value();
  while (!protocol.done() && protocol.stage().kind != StageKind::kCycle) {
    protocol.prepare(w);
    if (!w.step()) throw std::runtime_error("bench accuracy: preparing the sample: " + w.failure()->message);
    const ProtocolEvents ev = protocol.after_step(w);
    if (ev.failed) throw std::runtime_error("bench accuracy: preparing the sample: " + protocol.failure());
    if (ev.stage_done)
      std::fprintf(log, "  stage %s done at step %lld, t = %g t_s\n",
                   protocol.def().stages[static_cast<std::size_t>(ev.completed_stage)].name.c_str(),
                   static_cast<long long>(w.step_count()), w.time());
  }
  protocol.prepare(w);  // the loads of the start of cycling (gravity off)
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(log, "  prepared in %.1f s (%lld steps)\n", seconds, static_cast<long long>(w.step_count()));
  const std::vector<std::uint8_t> raw = w.save_state();
  std::string bytes(reinterpret_cast<const char*>(raw.data()), raw.size());
  io::ensure_directory(dir);
  io::write_atomic(bin, bytes);
  io::write_atomic(key_file, key(bytes));  // after the state
  return Prepared{std::move(w), std::move(bytes), seconds};
}

/// The scene of a setting: the grains and walls placed as in the prepared sample, at rest, without
/// contact memory (see study.h), with the setting's integrator, dt and skin.
SceneDef start_scene(const World& prepared, SceneDef s, const Setting& st) {
  for (int i = 0; i < prepared.grain_count(); ++i) {
    GrainDef& g = s.grains[static_cast<std::size_t>(i)];
    g.position = prepared.position(i);
    g.angle = prepared.angle(i);
    g.velocity = Vec2::Zero();
    g.omega = 0.0;
  }
  for (int k = 0; k < kWallCount; ++k)
    if (s.walls[static_cast<std::size_t>(k)])
      s.walls[static_cast<std::size_t>(k)]->position = prepared.wall(static_cast<WallSide>(k)).position;
  s.gravity = prepared.gravity();
  s.integrator = st.integrator;
  s.dt = st.dt;
  s.skin = st.skin;
  return s;
}

// [SECTION] one setting

std::vector<std::pair<std::uint64_t, double>> plastic_slip_by_key(const World& w) {
  std::vector<std::pair<std::uint64_t, double>> out;
  w.for_each_contact([&](const ContactView& c) {
    if (c.wall < 0) out.emplace_back(pair_key(c.i, c.j), c.plastic_slip());
  });
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Vec2> positions(const World& w) {
  std::vector<Vec2> p(static_cast<std::size_t>(w.grain_count()));
  for (int i = 0; i < w.grain_count(); ++i) p[static_cast<std::size_t>(i)] = w.position(i);
  return p;
}

Outcome run_setting(const SceneFile& file, const StageDef& cycle_stage, const World& prepared,
                    const Setting& st, int K, double hold, int threads, std::FILE* log) {
  Outcome o;
  o.setting = st;
  o.cycles = K;
  o.threads = threads;
  const SceneDef scene = start_scene(prepared, file.scene, st);
  Result<World> made = World::create(scene);
  if (!made) {
    o.failure = made.error();
    return o;
  }
  World w = std::move(made).value();
  w.set_threads(threads);
  ProtocolDef pd;
  pd.p0 = file.protocol->p0;
  StageDef stage = cycle_stage;
  stage.cycles = K;
  stage.t0 = st.t0;
  pd.stages = {stage};
  Result<Protocol> pm = Protocol::create(pd, scene);
  if (!pm) throw UsageError(file.path + ": " + pm.error());
  Protocol protocol = std::move(pm).value();

  // The strain set [choice]: as the run command chooses it (centroids within strain_radius of the
  // box centre), but from the common initial condition, so that every setting measures γ on the
  // same grains and the same triangles; γ_N is the strain of the change of the displacement
  // gradient since the start of cycling (the gradient is linear in the positions).
  const std::vector<Vec2> initial = positions(w);
  const auto wall_pos = [&](WallSide s) { return w.wall(s).position; };
  const Vec2 centre(0.5 * (wall_pos(WallSide::kLeft) + wall_pos(WallSide::kRight)),
                    0.5 * (wall_pos(WallSide::kBottom) + wall_pos(WallSide::kTop)));
  Result<StrainGauge> g = StrainGauge::create(initial, centre, file.measure.strain_radius);
  if (!g) throw UsageError(file.path + ": cannot measure strain: " + g.error());
  const StrainGauge gauge = std::move(g).value();

  // The hold: the loads of the start of cycling (σ1(0), σ2(0) on the stress-controlled walls; the
  // prepared sample already has the cycling stage's gravity) for a fixed time, the same for every
  // setting; then the cycling stage starts at this step.
  o.hold_steps = std::llround(hold / st.dt);
  for (int k = 0; k < kWallCount; ++k) {
    const auto& wd = scene.walls[static_cast<std::size_t>(k)];
    if (!wd || wd->mode != WallMode::kStress) continue;
    const auto side = static_cast<WallSide>(k);
    w.set_wall_stress(side, side == WallSide::kBottom || side == WallSide::kTop ? protocol.sigma1_at(0.0)
                                                                                : protocol.sigma2_at(0.0));
  }
  for (std::int64_t n = 0; n < o.hold_steps; ++n)
    if (!w.step()) {
      o.failure = "during the hold: " + w.failure()->message;
      return o;
    }
  protocol.set_state(ProtocolState{0, w.step_count(), -1});

  const Mat2 gradient_start = gauge.measure(positions(w)).gradient;
  o.gamma = {0.0};
  std::vector<std::pair<std::uint64_t, double>> xi_start =
      plastic_slip_by_key(w);  // K = 1: the start of cycling
  const std::int64_t total = protocol.steps_per_cycle() * K + o.hold_steps;
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = cpu_seconds();
  auto last_log = start;
  double measuring = 0.0, measuring_cpu = 0.0;  // spent in the per-cycle readings, not part of the cost
  for (;;) {
    protocol.prepare(w);
    if (!w.step()) {
      o.failure = w.failure()->message;
      break;
    }
    const ProtocolEvents ev = protocol.after_step(w);
    if (ev.failed) {
      o.failure = protocol.failure();
      break;
    }
    if (ev.cycle_end) {
      const auto m0 = std::chrono::steady_clock::now();
      const double c0 = cpu_seconds();
      o.gamma.push_back(strain_reading(gauge.measure(positions(w)).gradient - gradient_start).gamma);
      if (ev.cycles_done == K - 1) xi_start = plastic_slip_by_key(w);
      measuring += std::chrono::duration<double>(std::chrono::steady_clock::now() - m0).count();
      measuring_cpu += cpu_seconds() - c0;
    }
    if (protocol.done()) {
      o.ok = true;
      break;
    }
    if ((w.step_count() & 1023) == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_log).count() >= 30.0) {
        last_log = now;
        const double s = std::chrono::duration<double>(now - start).count();
        const double frac = static_cast<double>(w.step_count()) / static_cast<double>(total);
        std::fprintf(log, "    step %lld of %lld (%.0f %%), %s left\n",
                     static_cast<long long>(w.step_count()), static_cast<long long>(total), 100.0 * frac,
                     clock_time(s / frac - s).c_str());
        std::fflush(log);
      }
    }
  }
  o.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() - measuring;
  o.seconds = cpu_seconds() - cpu_start - measuring_cpu;
  o.steps = w.step_count() - o.hold_steps;
  if (!o.ok) return o;
  o.phi = measure_packing(w).phi;
  double fn_sum = 0.0;
  int n = 0;
  w.for_each_contact([&](const ContactView& c) {
    if (c.wall >= 0) return;
    fn_sum += std::abs(c.fn);
    ++n;
  });
  o.contacts = n;
  o.mean_fn = n > 0 ? fn_sum / n : kNaN;
  const std::vector<std::pair<std::uint64_t, double>> xi_end = plastic_slip_by_key(w);
  auto a = xi_start.begin();
  for (const auto& [key, xi] : xi_end) {
    while (a != xi_start.end() && a->first < key) ++a;
    if (a != xi_start.end() && a->first == key) o.dxi.emplace_back(key, xi - a->second);
  }
  o.state_hash = w.state_hash();
  return o;
}

// [SECTION] cache

/// One setting's outcome as text: "key value" lines, then one "dxi KEY VALUE" line per contact.
std::string to_text(const Outcome& o, const std::string& study_key) {
  std::string s = "# ratchet bench accuracy: the outcome of one setting (" + o.setting.label() + ")\n";
  s += "study " + study_key + "\n";
  s += std::string("integrator ") + integrator_key(o.setting.integrator) + "\n";
  s += "dt " + g17(o.setting.dt) + "\nt0 " + g17(o.setting.t0) + "\nskin " + g17(o.setting.skin) + "\n";
  s += "ok " + std::to_string(o.ok ? 1 : 0) + "\n";
  std::string failure = one_line(o.failure);
  s += "failure " + failure + "\n";
  s += "cycles " + std::to_string(o.cycles) + "\nsteps " + std::to_string(o.steps) + "\n";
  s += "seconds " + g17(o.seconds) + "\nwall_seconds " + g17(o.wall_seconds) + "\nthreads " +
       std::to_string(o.threads) + "\n";
  s += "gamma";
  for (const double v : o.gamma) s += " " + g17(v);
  s += "\nphi " + g17(o.phi) + "\nmean_fn " + g17(o.mean_fn) + "\ncontacts " + std::to_string(o.contacts) +
       "\n";
  s += "state_hash " + std::to_string(o.state_hash) + "\n";
  s += "hold_steps " + std::to_string(o.hold_steps) + "\n";
  s += "dxi_count " + std::to_string(o.dxi.size()) + "\n";
  for (const auto& [k, v] : o.dxi) s += "dxi " + std::to_string(k) + " " + g17(v) + "\n";
  return s;
}

/// The cached outcome of `st` for this study, if a complete one is there.
std::optional<Outcome> read_cached(const fs::path& path, const Setting& st, const std::string& study_key,
                                   int K) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  Outcome o;
  std::string line, key, integrator;
  bool study_ok = false;
  std::size_t dxi_count = 0;
  bool have_count = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    ls >> key;
    // A value that may be "nan" or "inf" (istream's >> refuses them; g17 writes them).
    const auto number = [&ls] {
      std::string v;
      ls >> v;
      return std::strtod(v.c_str(), nullptr);
    };
    if (key == "study") {
      std::string v;
      ls >> v;
      study_ok = v == study_key;
    } else if (key == "integrator") {
      ls >> integrator;
      o.setting.integrator = integrator == "verlet" ? IntegratorKind::kVerlet : IntegratorKind::kGear5;
    } else if (key == "dt") {
      ls >> o.setting.dt;
    } else if (key == "t0") {
      ls >> o.setting.t0;
    } else if (key == "skin") {
      ls >> o.setting.skin;
    } else if (key == "ok") {
      int v = 0;
      ls >> v;
      o.ok = v == 1;
    } else if (key == "failure") {
      o.failure = line.size() > 8 ? line.substr(8) : "";
    } else if (key == "cycles") {
      ls >> o.cycles;
    } else if (key == "steps") {
      ls >> o.steps;
    } else if (key == "seconds") {
      ls >> o.seconds;
    } else if (key == "wall_seconds") {
      o.wall_seconds = number();
    } else if (key == "threads") {
      ls >> o.threads;
    } else if (key == "gamma") {
      double v;
      while (ls >> v) o.gamma.push_back(v);
    } else if (key == "phi") {
      o.phi = number();
    } else if (key == "mean_fn") {
      o.mean_fn = number();
    } else if (key == "contacts") {
      ls >> o.contacts;
    } else if (key == "state_hash") {
      ls >> o.state_hash;
    } else if (key == "hold_steps") {
      ls >> o.hold_steps;
    } else if (key == "dxi_count") {
      ls >> dxi_count;
      have_count = true;
    } else if (key == "dxi") {
      std::uint64_t k = 0;
      std::string v;
      ls >> k >> v;
      o.dxi.emplace_back(k, std::strtod(v.c_str(), nullptr));
    }
  }
  // Complete, of this study and this setting (a file cut short by a kill has fewer dxi lines).
  if (!study_ok || !have_count || o.dxi.size() != dxi_count || !(o.setting == st) || o.cycles != K)
    return std::nullopt;
  if (o.ok && o.gamma.size() != static_cast<std::size_t>(K) + 1) return std::nullopt;
  o.cached = true;
  return o;
}

}  // namespace

// [SECTION] study

const Row* Study::find(const Setting& s) const {
  for (const Row& r : rows)
    if (r.outcome.setting == s) return &r;
  return nullptr;
}

Study run_study(const Options& o, std::FILE* log) {
  if (o.cycles < 1) throw UsageError("--cycles: must be >= 1");
  const SceneFile file = load_scene_file(o.scene);
  if (!file.protocol) throw UsageError(o.scene + ": the scene has no [protocol]: nothing to cycle");
  const StageDef* cycle_stage = nullptr;
  for (const StageDef& s : file.protocol->stages)
    if (s.kind == StageKind::kCycle) {
      cycle_stage = &s;
      break;
    }
  if (!cycle_stage) throw UsageError(o.scene + ": the scene's [protocol] has no cycling stage");

  Study st;
  st.scene_path = o.scene;
  st.scene_name = file.scene.name;
  st.cycles = o.cycles;
  st.hold = o.hold;
  if (!(o.hold >= 0.0) || !std::isfinite(o.hold)) throw UsageError("--hold: must be >= 0");
  st.tolerance = o.tolerance;
  st.grid = make_grid(file.scene, cycle_stage->t0, o);
  // Every setting's dt (the sweep's, and the scene's own in the t0 and skin sweeps), so that all
  // start cycling from the same held state.
  std::vector<double> all_dts = st.grid.dts;
  for (const Setting& s : st.grid.settings) all_dts.push_back(s.dt);
  for (const double dt : all_dts) {
    const double n = o.hold / dt;
    if (std::abs(n - std::round(n)) > 1e-9 * std::max(1.0, n))
      throw UsageError("--hold " + format("%g", o.hold) +
                       " is not a whole number of steps of dt = " + format("%g", dt));
  }
  st.dir = o.out.empty() ? fs::path("out/accuracy") / fs::path(o.scene).stem() : fs::path(o.out);
  io::ensure_directory(st.dir / "settings");

  Prepared prepared = prepare(file, st.dir, o.threads, log);
  st.prepare_seconds = prepared.seconds;
  // Everything a cached outcome depends on: the scene text (protocol, measurements), the prepared
  // sample, K, the engine's version, and the thread count (the results are the same on any, the
  // cost is not: a study compares costs measured on as many threads).
  const std::string study_key =
      hex(fnv1a(prepared.bytes, fnv1a(file.text, fnv1a(std::to_string(o.cycles) + " " + g17(o.hold) + " " +
                                                       std::to_string(kStudyFormat) + " " RATCHET_VERSION +
                                                       " threads " + std::to_string(o.threads)))));

  std::vector<Setting> todo = st.grid.settings;
  if (st.grid.verify) todo.push_back(*st.grid.verify);
  std::fprintf(log, "%zu settings, %d cycle%s each from the prepared sample (%d grains), %d thread%s\n",
               todo.size(), o.cycles, o.cycles == 1 ? "" : "s", prepared.world.grain_count(), o.threads,
               o.threads == 1 ? "" : "s");
  std::vector<Outcome> outcomes;
  const auto t_start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < todo.size(); ++k) {
    const Setting& s = todo[k];
    const fs::path path = st.dir / "settings" / (s.id() + ".txt");
    std::optional<Outcome> cached = read_cached(path, s, study_key, o.cycles);
    Outcome out;
    if (cached) {
      out = std::move(*cached);
    } else {
      const double steps = 2.0 * s.t0 / s.dt * o.cycles;
      std::fprintf(
          log, "[%s] %zu/%zu %s: %.0f steps ...\n",
          clock_time(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count())
              .c_str(),
          k + 1, todo.size(), s.label().c_str(), steps);
      std::fflush(log);
      out = run_setting(file, *cycle_stage, prepared.world, s, o.cycles, o.hold, o.threads, log);
      io::write_atomic(path, to_text(out, study_key));
    }
    if (out.ok)
      std::fprintf(log, "  %-44s %s%10.2f s/cycle  gamma_K %.6e  phi %.6f\n", s.label().c_str(),
                   out.cached ? "(cached) " : "", out.seconds_per_cycle(), out.gamma_k(), out.phi);
    else
      std::fprintf(log, "  %-44s %sFAILED: %s\n", s.label().c_str(), out.cached ? "(cached) " : "",
                   out.failure.c_str());
    std::fflush(log);
    outcomes.push_back(std::move(out));
  }

  // Rows and errors.
  if (st.grid.verify) {
    st.verify = outcomes.back();
    outcomes.pop_back();
  }
  for (Outcome& out : outcomes) {
    Row r;
    r.outcome = std::move(out);
    st.rows.push_back(std::move(r));
  }
  const auto index_of = [&](const Setting& s) {
    for (std::size_t i = 0; i < st.rows.size(); ++i)
      if (st.rows[i].outcome.setting == s) return static_cast<int>(i);
    return -1;
  };
  st.reference = index_of(st.grid.reference);
  st.dt_reference = index_of(st.grid.dt_reference);
  st.base = index_of(st.grid.base);
  const Outcome& ref = st.rows[static_cast<std::size_t>(st.reference)].outcome;
  const Outcome& dref = st.rows[static_cast<std::size_t>(st.dt_reference)].outcome;
  if (!ref.ok)
    throw std::runtime_error("bench accuracy: the reference run (" + ref.setting.label() +
                             ") failed: " + ref.failure);
  const SceneDef& sd = file.scene;
  for (Row& r : st.rows) {
    const Setting& s = r.outcome.setting;
    r.vs_reference = compare(r.outcome, ref);
    r.vs_dt_reference = compare(r.outcome, dref);
    r.in_dt_sweep = s.t0 == st.grid.dt_sweep_t0 && s.skin == sd.skin &&
                    std::find(st.grid.integrators.begin(), st.grid.integrators.end(), s.integrator) !=
                        st.grid.integrators.end() &&
                    std::find(st.grid.dts.begin(), st.grid.dts.end(), s.dt) != st.grid.dts.end();
    r.in_t0_sweep = s.integrator == sd.integrator && s.dt == sd.dt && s.skin == sd.skin &&
                    std::find(st.grid.t0s.begin(), st.grid.t0s.end(), s.t0) != st.grid.t0s.end();
    r.in_skin_sweep = s.integrator == sd.integrator && s.dt == sd.dt && s.t0 == st.grid.dt_sweep_t0 &&
                      std::find(st.grid.skins.begin(), st.grid.skins.end(), s.skin) != st.grid.skins.end();
  }
  if (st.verify && st.verify->ok) st.reference_vs_verify = compare(ref, *st.verify);

  // The Pareto front of cost against the error of γ_K, over the runs that completed.
  std::vector<double> cost, err;
  for (const Row& r : st.rows) {
    cost.push_back(r.outcome.ok ? r.outcome.seconds_per_cycle() : kNaN);
    err.push_back(r.outcome.ok ? r.vs_reference.gamma : kNaN);
  }
  st.front = pareto_front(cost, err);
  for (const int i : st.front) st.rows[static_cast<std::size_t>(i)].on_front = true;
  for (std::size_t i = 0; i < st.rows.size(); ++i) {
    if (!std::isfinite(err[i]) || err[i] > o.tolerance) continue;
    if (st.recommended < 0 || cost[i] < cost[static_cast<std::size_t>(st.recommended)])
      st.recommended = static_cast<int>(i);
  }
  return st;
}

// [SECTION] helpers

std::vector<int> pareto_front(const std::vector<double>& cost, const std::vector<double>& error) {
  std::vector<int> idx;
  for (std::size_t i = 0; i < cost.size() && i < error.size(); ++i)
    if (std::isfinite(cost[i]) && std::isfinite(error[i])) idx.push_back(static_cast<int>(i));
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    return cost[ua] != cost[ub]     ? cost[ua] < cost[ub]
           : error[ua] != error[ub] ? error[ua] < error[ub]
                                    : a < b;
  });
  // Sweep by increasing cost: a point is on the front iff its error is below every cheaper point's
  // (equal cost and error: the first one only, the others add nothing).
  std::vector<int> front;
  double best = HUGE_VAL;
  for (const int i : idx) {
    const double e = error[static_cast<std::size_t>(i)];
    if (e < best) {
      front.push_back(i);
      best = e;
    }
  }
  return front;
}

std::vector<double> successive_orders(const std::vector<double>& values) {
  std::vector<double> p;
  for (std::size_t k = 0; k + 2 < values.size(); ++k) {
    const double a = std::abs(values[k] - values[k + 1]), b = std::abs(values[k + 1] - values[k + 2]);
    p.push_back(a > 0.0 && b > 0.0 ? std::log2(a / b) : kNaN);
  }
  return p;
}

}  // namespace ratchet::app::accuracy
