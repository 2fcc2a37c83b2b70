// `ratchet bench accuracy` (issue 7): what accuracy costs. A grid of settings that trade accuracy
// for time — time step, integrator, loading half-period t0, neighbour-list skin — each cycled K
// times from one prepared sample, timed, and compared with a converged reference run.
//
// [SECTION] index
//   Setting   one point of the grid: integrator, dt, t0, skin
//   Outcome   what one run of a setting measured (raw readings, cached per setting)
//   Errors    an outcome against another (the reference): γ, Φ, Δγ, mean |f_n|, per-contact Δξ
//   Options   the command line: scene, output directory, K, tolerance, the grid's axes
//   Grid      the settings of a study, its base, its reference
//   Study     every outcome with its errors, the Pareto front, the recommendation
//   helpers   pareto_front, successive_orders, parse_tolerance (pure, tested)
//
// The initial condition [choice]: the scene's protocol is run once, at the scene's own dt and
// integrator, up to its first cycling stage (the prepared sample, cached as DIR/prepared.bin).
// Every setting — the reference included — then starts from a World built from that state's grain
// placements and wall positions, at rest and without contact memory (a SceneDef cannot carry the
// tangential springs, and a checkpoint can only be restored into the dt and integrator it was
// written with), so that all of them start from the identical initial condition. Each then holds
// the loads of the start of cycling for Options::hold (the contacts rebuild their tangential
// springs; the cost of the hold is not counted), then cycles K times. γ is measured on one strain
// set and triangulation, chosen from the common initial condition, as the strain of the change of
// the displacement gradient since the start of cycling.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ratchet/sim/world/scene_def.h"

namespace ratchet::app::accuracy {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// [SECTION] Setting
struct Setting {
  IntegratorKind integrator = IntegratorKind::kGear5;
  double dt = 0.05;    ///< time step (unit: t_s)
  double t0 = 4000.0;  ///< loading half-period (unit: t_s); a cycle is 2 t0
  double skin = 0.1;   ///< neighbour-list skin (unit: ℓ)

  /// Unique and file-name safe: "gear5_dt0.05_t04000_skin0.1".
  std::string id() const;
  /// For tables: "Gear-5 dt=0.05 t0=4000 skin=0.1".
  std::string label() const;
  friend bool operator==(const Setting&, const Setting&) = default;
};
const char* integrator_name(IntegratorKind kind);  ///< "Gear-5", "Verlet"
const char* integrator_key(IntegratorKind kind);   ///< "gear5", "verlet"

// [SECTION] Outcome
struct Outcome {
  Setting setting;
  bool ok = false;
  std::string failure;  ///< why a run failed (a numerical failure: e.g. the time step is unstable)
  int cycles = 0;
  std::int64_t steps = 0;  ///< steps of the cycling
  /// CPU time of the cycling steps, all threads (unit: s): what the setting costs. On a machine
  /// shared with other jobs it is steadier than the wall time, which is kept beside it.
  double seconds = 0.0;
  double wall_seconds = kNaN;  ///< wall time of the same steps (unit: s)
  int threads = 1;
  std::vector<double> gamma;  ///< γ_N at the end of cycle N = 0 … K (γ_0 = 0)
  double phi = kNaN;          ///< Φ after K cycles
  double mean_fn = kNaN;      ///< mean |f_n| over grain–grain contacts after K cycles (unit: k_n ℓ)
  int contacts = 0;           ///< grain–grain contacts after K cycles
  /// Per grain–grain contact present at both ends of the last cycle: its key and the change of its
  /// plastic slip ξ = ξ_total − ξ_e over that cycle (unit: ℓ), sorted by key.
  std::vector<std::pair<std::uint64_t, double>> dxi;
  std::int64_t hold_steps = 0;   ///< steps of the hold before cycling (not part of the cost)
  std::uint64_t state_hash = 0;  ///< World::state_hash() after K cycles
  bool cached = false;           ///< read back from an earlier invocation (its cost is from then)

  double seconds_per_cycle() const { return cycles > 0 ? seconds / cycles : kNaN; }
  double wall_seconds_per_cycle() const { return cycles > 0 ? wall_seconds / cycles : kNaN; }
  double us_per_step() const { return steps > 0 ? seconds / static_cast<double>(steps) * 1e6 : kNaN; }
  double gamma_k() const { return gamma.empty() ? kNaN : gamma.back(); }
  /// Δγ of the last cycle, γ_K − γ_{K−1}.
  double dgamma() const { return gamma.size() < 2 ? kNaN : gamma.back() - gamma[gamma.size() - 2]; }
};

// [SECTION] Errors
/// An outcome against a reference. Relative errors |x − x_ref| / |x_ref| for γ_K, Δγ_K and mean
/// |f_n|; the absolute error for Φ (a fraction already); for the ratchet field the relative L2
/// error ‖Δξ − Δξ_ref‖ / ‖Δξ_ref‖ over the contacts present in both.
struct Errors {
  double gamma = kNaN, phi = kNaN, dgamma = kNaN, fn = kNaN, xi = kNaN;
  int shared = 0;       ///< contacts in both Δξ lists
  int reference_n = 0;  ///< contacts in the reference's list
};
Errors compare(const Outcome& o, const Outcome& reference);

// [SECTION] Options
struct Options {
  std::string scene;
  std::string out;  ///< output directory; default out/accuracy/<scene stem>
  int cycles = 2;   ///< K
  /// Before cycling, every setting holds the loads of the start of cycling for this long, so that
  /// the contacts rebuild the tangential memory the initial condition lacks (unit: t_s).
  double hold = 200.0;
  double tolerance = 0.01;  ///< on the relative error of γ_K, for the recommendation
  // The grid's axes; empty = the defaults (see make_grid).
  std::vector<double> dts, t0s, skins;
  std::vector<IntegratorKind> integrators;
  std::optional<double> dt_sweep_t0;  ///< t0 of the dt and skin sweeps (default: the smallest t0)
  bool quick = false;
  /// One more run, Gear-5 at half the reference's dt and its t0, to show that the reference is the
  /// most accurate point of the grid in the time step (its distance to the finer run is the
  /// smallest). Its t0 error is what the quasi-static check (doubling t0) shows.
  bool verify_reference = false;
  int threads = 1;
};

/// "1%", "0.5 %" → 0.01, 0.005; "0.01" → 0.01. Throws UsageError for anything else or ≤ 0.
double parse_tolerance(const std::string& text);

// [SECTION] Grid
struct Grid {
  Setting base;                   ///< the scene's own setting (its integrator, dt, cycling t0, skin)
  Setting reference;              ///< Gear-5, the smallest dt, the longest t0, the scene's skin
  Setting dt_reference;           ///< Gear-5, the smallest dt, the dt sweep's t0: the dt errors' reference
  std::optional<Setting> verify;  ///< half the reference's dt (Options::verify_reference)
  std::vector<double> dts, t0s, skins;  ///< dts decreasing, t0s and skins increasing
  std::vector<IntegratorKind> integrators;
  double dt_sweep_t0 = 0.0;       ///< t0 of the dt and skin sweeps
  std::vector<Setting> settings;  ///< unique; the reference first
};
/// The grid for a scene (with a cycling stage). Defaults: dt 0.1, 0.05, 0.025, 0.0125, 0.00625 (and
/// the scene's dt if not among them); t0 = the scene's × 1/8, 1/4, 1/2, 1; skin 0.02, 0.1, 0.3 (and the
/// scene's); both integrators. Quick: dt 0.1, 0.05, 0.025; t0 × 1/2, 1; skin 0.02 and the scene's.
/// The dt sweep runs both integrators at dt_sweep_t0 (the smallest t0) with the scene's skin; the
/// t0 sweep the scene's integrator and dt; the skin sweep the scene's integrator and dt at
/// dt_sweep_t0. Throws UsageError.
Grid make_grid(const SceneDef& scene, double scene_t0, const Options& o);

// [SECTION] Study
struct Row {
  Outcome outcome;
  Errors vs_reference;     ///< against Grid::reference
  Errors vs_dt_reference;  ///< against Grid::dt_reference (same t0): the time-discretisation error
  bool in_dt_sweep = false, in_t0_sweep = false, in_skin_sweep = false;
  bool on_front = false;
};

struct Study {
  std::filesystem::path dir;
  std::string scene_path, scene_name;
  int cycles = 0;
  double hold = 0.0;
  double tolerance = 0.01;
  Grid grid;
  std::vector<Row> rows;  ///< one per grid setting, in grid order (the reference first)
  int reference = -1, dt_reference = -1, base = -1;  ///< row indices
  std::vector<int> front;         ///< rows on the Pareto front (ok rows), by increasing cost
  int recommended = -1;           ///< the cheapest row with err γ ≤ tolerance (−1: none)
  std::optional<Outcome> verify;  ///< the finer run, when asked for
  std::optional<Errors> reference_vs_verify;
  double prepare_seconds = 0.0;  ///< 0 when the prepared state came from the cache

  const Row* find(const Setting& s) const;
};

/// Runs (or reads back) every setting and computes the errors, the front and the recommendation.
/// Progress goes to `log`. Throws UsageError (bad scene or options) or std::runtime_error.
Study run_study(const Options& o, std::FILE* log);

/// Writes accuracy.csv, accuracy.md, pareto.png and pareto.csv into study.dir.
void write_report(const Study& study);
/// The summary printed at the end (the orders, the quasi-static check, skins, the recommendation).
std::string summary(const Study& study);

// [SECTION] helpers
/// Indices of the non-dominated points — no other point has cost ≤ and error ≤ with one of them
/// strictly less — by increasing cost (ties: increasing error). Points with a NaN are left out.
std::vector<int> pareto_front(const std::vector<double>& cost, const std::vector<double>& error);
/// Observed orders from values at halving steps x_0 (largest dt), x_1, …: p_k = log2(|x_k − x_{k+1}|
/// / |x_{k+1} − x_{k+2}|), which needs no reference (Richardson). NaN where a difference is 0.
std::vector<double> successive_orders(const std::vector<double>& values);

}  // namespace ratchet::app::accuracy
