// The DEM engine: grains and walls as arrays, stepped through an explicit pipeline
// (predict → neighbours → contacts → walls → correct), each phase timed (Box2D's b2World_Step).
//
// [SECTION] index
//   World        construction from a SceneDef, the step, state accessors
//   ContactView  what a contact looks like from outside (outputs, measurements, renderer)
//   StepProfile  time per phase, for `ratchet bench step`
//   Failure      a numerical failure: the step, the grains and the likely cause
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ratchet/sim/core/math.h"
#include "ratchet/sim/core/result.h"
#include "ratchet/sim/world/scene_def.h"

namespace ratchet {

/// Where the time of the steps so far went (unit: seconds), and what was done.
struct StepProfile {
  double predict = 0.0, neighbours = 0.0, contacts = 0.0, walls = 0.0, integrate = 0.0;
  /// Thread 0's time at the step's two barriers, waiting for the other threads (0 on one thread):
  /// with several threads, the phases above are thread 0's own work.
  double waits = 0.0;
  std::int64_t steps = 0;
  std::int64_t pair_checks = 0;      ///< candidate pairs tested (grain–grain)
  std::int64_t contact_updates = 0;  ///< grain–grain contacts with an overlap, force and memory updated
  std::int64_t pairs_apart = 0;      ///< candidate pairs skipped as proven apart (no overlap computed)
  std::int64_t wall_contacts = 0;    ///< grain–wall contacts updated
  std::int64_t rebuilds = 0;         ///< neighbour-list builds
  double total() const { return predict + neighbours + contacts + walls + integrate + waits; }
};

/// A numerical failure: the run must stop. `message` names the step, the grains and the likely cause.
struct Failure {
  std::int64_t step = 0;
  std::string message;
};

/// The largest time step this engine recommends for a scene, and what sets it: a fraction of the
/// stability bounds measured for its integrator (README, The engine: Stability), from the grains'
/// stiffest contacts, the viscosity on their rotation, and the stress walls' masses.
struct TimeStepAdvice {
  double dt = 0.0;    ///< (unit: t_s)
  std::string limit;  ///< what sets it, e.g. "the stiffest contact, of grain 12"
  int grain = -1;     ///< the grain that sets it, or −1 (a wall)
};

/// One active contact, as outputs and measurements see it.
struct ContactView {
  int i = 0;          ///< grain id
  int j = 0;          ///< the other grain's id, or −1 − side for a wall (see `wall`)
  int wall = -1;      ///< WallSide as an int for a grain–wall contact, −1 for grain–grain
  Vec2 point;         ///< overlap centroid, world frame (unit: ℓ)
  Vec2 normal;        ///< unit normal; the force on i is along +normal
  double area = 0.0;  ///< overlap area (unit: ℓ²)
  double fn = 0.0;    ///< elastic normal force k_n A / L_c (unit: k_n ℓ)
  double ft = 0.0;    ///< elastic tangential force −k_t ξ_e along t = ẑ × n (unit: k_n ℓ)
  Vec2 force;         ///< total force on i, viscous part included (unit: k_n ℓ)
  double xi_elastic = 0.0, xi_total = 0.0;  ///< tangential memory (unit: ℓ); 0 without friction
  bool sliding = false;
  double plastic_slip() const { return xi_total - xi_elastic; }
};

/// The state of one wall.
struct WallView {
  WallSide side = WallSide::kBottom;
  WallMode mode = WallMode::kFixed;
  double position = 0.0;       ///< the wall line (unit: ℓ)
  double velocity = 0.0;       ///< along +x or +y (unit: ℓ/t_s)
  double stress = 0.0;         ///< applied stress, kStress walls (unit: k_n)
  double contact_force = 0.0;  ///< normal force the grains exert on the wall, along the wall normal
                               ///< into the solid, i.e. positive when pushed (unit: k_n ℓ)
};

class World {
 public:
  /// Builds the model the scene asks for. Fails with one line if the definition is invalid.
  static Result<World> create(const SceneDef& scene);

  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&);
  ~World();

  /// Advances one time step. Returns false on a numerical failure: the state is then the last
  /// one that passed a health check, and failure() says what happened.
  bool step();
  /// Advances up to `steps` steps, stopping at a failure. Returns false on a failure.
  bool advance(std::int64_t steps);
  /// The same, calling `after_each` after every step that did not fail, on the calling thread, and
  /// stopping when it returns false. It may read and change the world as between two step()
  /// calls (the walls' loads, say). With several threads the contact loop's team stays together
  /// across the steps and waits while it runs, where each step() opens a parallel region of its
  /// own. An exception it throws stops the steps and leaves advance() after the step it followed.
  bool advance(std::int64_t steps, const std::function<bool()>& after_each);
  const std::optional<Failure>& failure() const;
  /// The recommended time step for this scene (the health check's message names it too).
  TimeStepAdvice time_step_advice() const;

  /// Threads for the contact loop (OpenMP); results are bitwise the same for any count.
  void set_threads(int threads);
  int threads() const;
  /// The CPUs this process may run on (its affinity mask; all online ones elsewhere), read once.
  /// More threads than this give the same results but take turns on the CPUs at every barrier of
  /// a step: paper_small.toml took 2.8 s on 8 threads against 0.6 s on 2 on a 2-CPU machine.
  static int usable_cpus();

  // [SECTION] state
  const SceneDef& scene() const;
  int grain_count() const;
  std::int64_t step_count() const;
  /// Whether to keep the keys of the contacts with tangential memory that end, for
  /// take_ended_contacts(): a measurement of slip per contact must know that a contact's memory
  /// started again. Keys as frame.h's pair_key(i, j): (i << 32) | j with i < j for two grains, j =
  /// −1 − side (as ContactView::j) for a grain and a wall. Off by default; costs nothing per step
  /// but where a contact ends.
  void record_ended_contacts(bool on);
  /// The contacts that ended since the last call (sorted, each once), and forgets them.
  std::vector<std::uint64_t> take_ended_contacts();
  double time() const;  ///< (unit: t_s)
  const ConvexPolygon& shape(int i) const;
  double mass(int i) const;     ///< (unit: ρ ℓ²)
  double inertia(int i) const;  ///< (unit: ρ ℓ⁴)
  Vec2 position(int i) const;
  double angle(int i) const;
  Vec2 velocity(int i) const;
  double omega(int i) const;
  bool has_wall(WallSide side) const;
  WallView wall(WallSide side) const;
  /// Changes the applied stress of a stress-controlled wall (the protocol's loads).
  void set_wall_stress(WallSide side, double stress);
  /// Switches gravity (the protocol turns it off after settling). Starts as the scene's; saved in
  /// checkpoints. Absent = no gravity term at all.
  void set_gravity(std::optional<Vec2> gravity);
  const std::optional<Vec2>& gravity() const;

  /// The grains' translational and rotational kinetic energy plus the stress-controlled walls'
  /// (unit: k_n ℓ²): what the protocol's rest criteria divide by the grain count.
  double kinetic_energy() const;
  /// Gravitational potential energy −Σ m g·r (0 without gravity).
  double potential_energy_gravity() const;
  /// Elastic energy stored at grain–wall contacts: Σ k_n A²/(2 L_c) (exact for a straight wall).
  double wall_elastic_energy() const;

  /// Calls f(const ContactView&) for each active contact, grain–grain ones in key order, then
  /// grain–wall ones by grain and wall. Reports the forces of the last step.
  void for_each_contact(const std::function<void(const ContactView&)>& f) const;
  int contact_count() const;  ///< active grain–grain contacts
  /// Does this model carry tangential memory (friction in the scene)? False = none allocated.
  bool has_tangential_memory() const;
  std::size_t tangential_memory_size() const;  ///< slots allocated for tangential memory

  /// Hash of the whole dynamical state (bit patterns of every double); equal hashes = same state.
  std::uint64_t state_hash() const;

  const StepProfile& profile() const;
  void reset_profile();

  // [SECTION] checkpoints
  /// The whole state, contact memory and integrator history included, as bytes with a version
  /// header and the scene hash. The app writes them atomically.
  std::vector<std::uint8_t> save_state() const;
  /// Restores a state saved from the same scene. Fails with one line on a version mismatch,
  /// another scene, or a truncated or corrupt buffer.
  Result<bool> restore_state(std::span<const std::uint8_t> bytes);
  /// The last state that passed a health check (what to checkpoint after a failure).
  std::vector<std::uint8_t> save_last_good_state() const;

  struct Impl;

 private:
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratchet
