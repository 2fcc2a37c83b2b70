// sim::Protocol: the paper's experiment as a list of stages (MODEL.md, Protocol), each with its own
// loads, effects and stop criterion. The Protocol drives a World: before each step it sets the
// loads for the step's time (gravity, wall stresses), after each step it checks the stage's stop
// criterion and reports what happened (a stage met its criterion, a cycle ended, a stage failed).
//
// [SECTION] index
//   StageKind, StageDef  settle / compress / cycle and their parameters
//   ProtocolDef          p0 and the stages
//   ProtocolState        where a run is (saved beside the World in a run checkpoint)
//   Protocol             prepare() before World::step(), after_step() after it
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ratchet/sim/core/result.h"
#include "ratchet/sim/world/scene_def.h"

namespace ratchet {

class World;

enum class StageKind : std::uint8_t {
  kSettle,    ///< loads on, optionally gravity: until at rest
  kCompress,  ///< σ1 = σ2 = p0: until at rest with every wall's stress within a tolerance of p0
  kCycle,     ///< N load–unload cycles of σ1, σ2 = p0
};
const char* to_string(StageKind kind);

struct StageDef {
  std::string name;
  StageKind kind = StageKind::kSettle;
  /// The scene's gravity on during this stage (settle); off otherwise.
  bool gravity = false;

  // Rest criterion (settle, compress). Checked every `check_every` steps; met when it has held at
  // every check for `hold` time.
  double rest_ke = 1e-10;          ///< mean kinetic energy per grain below this (unit: k_n ℓ²)
  double stress_tolerance = 0.01;  ///< compress: |σ_wall − p0| ≤ tolerance · p0 on every wall
  double hold = 100.0;             ///< (unit: t_s)
  double max_duration = 1e5;       ///< the stage fails if not met by then (unit: t_s)
  int check_every = 20;            ///< steps

  // Cycling (MODEL.md, Protocol 4): σ1 = p0 + (√2/2) Δσ [1 − cos(π t/t0 + phase)], σ2 = p0.
  int cycles = 0;
  double t0 = 4000.0;      ///< loading half-period (unit: t_s); one cycle is 2 t0
  double amplitude = 0.6;  ///< Δσ / p0 (dimensionless)
  double phase = 0.0;      ///< (unit: rad)
};

struct ProtocolDef {
  double p0 = 1e-3;  ///< confining pressure (unit: k_n)
  std::vector<StageDef> stages;
};

/// Where a run is. Plain data, saved with the World in a run checkpoint.
struct ProtocolState {
  std::int32_t stage = 0;             ///< index of the current stage (== stage count: all done)
  std::int64_t stage_start_step = 0;  ///< World step at which the current stage started
  std::int64_t rest_since_step = -1;  ///< first check of the current run of passed checks, −1 none
};

/// What after_step() saw at this step.
struct ProtocolEvents {
  bool cycle_end = false;    ///< a cycle ended (the unloaded state, σ1 = p0); see cycles_done
  int cycles_done = 0;       ///< with cycle_end: cycles completed in the stage
  bool stage_done = false;   ///< the stage met its criterion (or ran its cycles); the next begins
  int completed_stage = -1;  ///< with stage_done: its index
  bool failed = false;       ///< the stage did not meet its criterion within max_duration
  bool any() const { return cycle_end || stage_done || failed; }
};

class Protocol {
 public:
  /// Checks the stages against the scene: stage names unique and non-empty, the walls the loads
  /// need (stress-controlled top and right, or bottom and left), 2 t0 a whole number of steps, …
  static Result<Protocol> create(const ProtocolDef& def, const SceneDef& scene);

  const ProtocolDef& def() const { return def_; }
  const ProtocolState& state() const { return state_; }
  void set_state(const ProtocolState& s) { state_ = s; }
  bool done() const { return state_.stage >= static_cast<int>(def_.stages.size()); }
  const StageDef& stage() const { return def_.stages[static_cast<std::size_t>(state_.stage)]; }
  /// Index of the stage named `name`, −1 if none.
  int find_stage(const std::string& name) const;

  /// Sets gravity and the wall stresses for the World's next step (its time t + dt).
  void prepare(World& world) const;
  /// Checks the stage's criterion after a step; when the stage is done the state moves on to the
  /// next stage (whose loads the next prepare() sets).
  ProtocolEvents after_step(const World& world);
  /// Why the stage failed (after `failed`): one line naming the stage, the criterion and the values.
  const std::string& failure() const { return failure_; }

  // [SECTION] readings
  /// Steps since the current stage started.
  std::int64_t stage_steps(const World& world) const;
  /// Time since the current stage started (unit: t_s).
  double stage_time(const World& world) const;
  /// Steps per cycle of the current (cycle) stage.
  std::int64_t steps_per_cycle() const;
  /// Current cycle (0-based) of a cycling stage: the one the next step belongs to; −1 otherwise.
  /// Right after kCycleEnd it is the number of cycles completed.
  int cycle(const World& world) const;
  /// The applied stresses at stage time t (unit: k_n): σ1 vertical, σ2 horizontal.
  double sigma1_at(double t) const;
  /// σ1 of stage `stage` at `t` into it (p0 outside a cycling stage).
  double sigma1_in(int stage, double t) const;
  double sigma2_at(double t) const;
  /// The measured stress of a wall: the grains' push over the current wall length (unit: k_n).
  static double wall_stress(const World& world, WallSide side);
  /// Mean kinetic energy per grain (unit: k_n ℓ²).
  static double ke_per_grain(const World& world);

 private:
  bool rest_met(const World& world, std::string* why) const;
  ProtocolDef def_;
  double dt_ = 0.0;
  std::optional<Vec2> gravity_;
  std::array<bool, kWallCount> stress_wall_{};
  ProtocolState state_;
  std::string failure_;
};

/// ProtocolState as bytes and back (fixed little-endian layout; fails on a wrong size).
std::vector<std::uint8_t> save_protocol_state(const ProtocolState& s);
Result<ProtocolState> load_protocol_state(std::span<const std::uint8_t> bytes);

}  // namespace ratchet
