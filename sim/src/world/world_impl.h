// World's private state (sim/src/world only).
//
// [SECTION] index
//   GrainState  integrator state per grain, as arrays (Gear's higher derivatives only for Gear-5)
//   WallDof     one wall's coordinate and its derivatives
//   PairOut     what the contact loop writes per candidate pair
//   World::Impl everything, plus the kernels chosen once from the scene's effects
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "ratchet/sim/contact/contact_law.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/world/world.h"
#include "world/line_vector.h"
#include "world/neighbours.h"
#include "world/spin_barrier.h"

namespace ratchet {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The axis a wall moves along: +y for bottom and top, +x for left and right.
inline Vec2 wall_axis(int k) {
  return k <= static_cast<int>(WallSide::kTop) ? Vec2(0.0, 1.0) : Vec2(1.0, 0.0);
}

/// Integrator state of the grains. x, v, a for both integrators; b, c, d (third to fifth
/// derivatives) are allocated only for Gear-5.
struct GrainState {
  detail::LineVector<Vec2> x, v, a, b, c, d;
  detail::LineVector<double> th, w, al, tb, tc, td;
};

struct WallDof {
  double x = 0.0, v = 0.0, a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  double stress = 0.0;  ///< applied stress (kStress)
};

/// Written by the contact loop for every candidate pair; all zero when the pair does not touch.
/// What the force sums read comes first, and a slot starts on 32 bytes: those 32 bytes lie in one
/// cache line (with 88-byte slots the torques were often in the next), and on two threads a pair
/// whose grains two threads sum moves one line between the cores, not two.
struct alignas(32) PairOut {
  Vec2 force = Vec2::Zero();  ///< on the first grain (unit: k_n ℓ)
  double torque_i = 0.0, torque_j = 0.0;
  Vec2 point = Vec2::Zero();  ///< overlap centroid relative to the first grain's centroid
  Vec2 normal = Vec2::Zero();
  double fn = 0.0, ft = 0.0, area = 0.0;
};

/// A grain–wall contact result, one slot per grain and wall.
struct WallOut {
  Vec2 force = Vec2::Zero();  ///< on the grain
  Vec2 point = Vec2::Zero();  ///< relative to the grain's centroid
  double torque = 0.0, fn = 0.0, ft = 0.0, area = 0.0;
};

/// What one thread of the force loops counts, in its own cache line; merged after the loops (sums
/// and minima of integers, and maxima: the same for any split of the work). `busy` is a timing, read
/// only to move the split.
struct alignas(64) ThreadTally {
  std::int64_t active = 0, skipped = 0;
  double busy = 0.0;                      ///< seconds the thread spent on its contacts and walls
  detail::NeighbourList::Farthest moved;  ///< its grains' farthest moves since the list was built
  std::int64_t bad_pair = std::numeric_limits<std::int64_t>::max();
  std::int64_t bad_wall = std::numeric_limits<std::int64_t>::max();
  /// On a step that ends with a health check: the first of its grains with a non-finite position or
  /// velocity after the correction.
  std::int64_t non_finite = std::numeric_limits<std::int64_t>::max();
  /// Keys of the grain–grain contacts with memory that ended in its pairs this pass, when the World
  /// records them (World::record_ended_contacts): a contact's end is rare, so this is seldom written.
  std::vector<std::uint64_t> ended;
};

/// A block's grain–wall contacts in grain order (walls in order within a grain): the wall and the
/// force on the grain along the wall's axis, what forces_end sums into the walls' reactions. Kept
/// by the thread that ran the block, so thread 0 reads these instead of the block's wall slots
/// (a cache line of its own).
struct alignas(64) WallTerms {
  struct Term {
    int wall;
    double along;
  };
  std::vector<Term> terms;
};

struct World::Impl {
  SceneDef scene;                  ///< not changed after World::create
  std::uint64_t scene_digest = 0;  ///< scene_hash(scene), taken once (checkpoints carry it)
  int n = 0;
  int threads = 1;

  // Constant per grain.
  std::vector<double> mass, inv_mass, inertia, inv_inertia, radius, req, area;

  // Dynamical state.
  GrainState g;
  std::array<WallDof, kWallCount> wall{};
  std::int64_t step = 0;
  detail::LineVector<ContactMemory> memory;       ///< per candidate pair, only with friction
  detail::LineVector<ContactMemory> wall_memory;  ///< per grain × wall, only with wall friction
  std::optional<Vec2> gravity;  ///< the scene's gravity, switched by the protocol (set_gravity)

  // Per step.
  detail::NeighbourList nl;
  detail::LineVector<Pose> pose;     ///< predicted poses
  detail::LineVector<Vec2> vel;      ///< predicted velocities
  detail::LineVector<double> omega;  ///< predicted angular velocities
  detail::LineVector<PairOut> pair_out;
  /// Per candidate pair, what the law needs of the two grains and does not change: L_c and the
  /// reduced mass (filled at each neighbour-list build, the same expressions as in the law's input).
  struct PairConst {
    double inv_length, reduced_mass;  ///< 1/L_c, m*
  };
  std::vector<PairConst> pair_const;
  /// Pairs proven apart. A pair found separate gets a bound on its clearance (separation_bound);
  /// it cannot touch before its two grains have moved, between them, that far. `travel` is an
  /// odometer per grain: a bound on the path of any of its points since the neighbour list was
  /// built, advanced at each contact loop from `travel_pose`, the pose it last saw. While
  /// travel[i] + travel[j] < limit the contact loop skips the pair: its result, no force and no
  /// memory, is known, and its slot is already clear. So skipping changes no result, bit for bit.
  struct Apart {
    double limit = 0.0;  ///< 0: not proven apart
    /// The step the pair was last bounded at: with a limit, since when it holds; without one, when
    /// the last look found no clearance (the next is some steps later). Far past at first.
    std::int64_t since = std::numeric_limits<std::int32_t>::min();
  };
  detail::LineVector<Apart> apart;  ///< per candidate pair
  detail::LineVector<double> travel;
  detail::LineVector<Pose> travel_pose;
  bool travel_reset = true;  ///< the odometers start again at the next force loops' poses
  /// The same for grains and walls: per grain, the odometer sum (its own plus the walls') below
  /// which its bounding circle cannot reach any wall; the walls' odometer and the lines it last saw.
  detail::LineVector<double> wall_apart;
  double wall_travel = 0.0;
  std::array<double, kWallCount> wall_seen{};
  /// No pair proven apart any more: after anything but the contact loop changed the memory.
  void forget_apart() {
    apart.assign(apart.size(), Apart{});
    wall_apart.assign(wall_apart.size(), 0.0);
  }
  /// overlap() takes pairs of at most 8 vertices each to overlap_detail::overlap_avx2_small on
  /// this processor (overlap_detail::small_pairs_take_avx2()): the contact loop calls it directly,
  /// without overlap()'s call and checks (20 instructions a pair, callgrind).
  bool small_pairs_avx2 = false;
  bool apart_cache = true;               ///< RATCHET_APART=off turns the skipping off (to compare)
  bool record_ended = false;             ///< World::record_ended_contacts
  std::vector<std::uint64_t> ended;      ///< the contacts that ended since take_ended_contacts()
  std::int64_t apart_skips = 0;          ///< pairs skipped in the last contact loop
  detail::LineVector<WallOut> wall_out;  ///< n × kWallCount
  /// Per grain, bit k: its slot for wall k holds a contact (area > 0). A grain skipped as clear of
  /// the walls has 0 here, as its slots are clear.
  detail::LineVector<std::uint8_t> wall_hit;
  detail::LineVector<Vec2> acc_new;  ///< accelerations from this step's forces
  detail::LineVector<double> alpha_new;
  std::array<double, kWallCount> wall_contact_force{};  ///< along the wall's axis, on the wall
  std::array<double, kWallCount> wall_acc_new{};
  std::int64_t active_pairs = 0;
  std::int64_t bad_pair = -1;  ///< first pair deeper than the model allows, this step
  std::int64_t bad_wall = -1;  ///< first grain×wall slot deeper than the model allows

  // Effects, decided once.
  bool gear = true;
  bool friction = false, wall_friction = false, viscous = false;
  std::array<bool, kWallCount> has_wall{};
  std::array<HalfPlane, kWallCount> plane{};
  double nu = 0.0;
  ContactParams params;
  std::array<ContactParams, kWallCount> wall_params;
  /// The force loops, one instantiation per set of effects. Every thread of evaluate_forces'
  /// parallel region calls them on its own block, with its own tally.
  /// A pair range [begin, end) of the neighbour list, or a grain range; `down`: walked from its
  /// last element to its first (walks_down).
  struct Range {
    std::int64_t begin, end;
    bool down = false;
  };
  void (*contact_kernel)(Impl&, double dt_memory, Range pairs, ThreadTally&) = nullptr;
  void (*wall_kernel)(Impl&, double dt_memory, Range grains, ThreadTally&, WallTerms&) = nullptr;
  std::vector<WallTerms> wall_terms;  ///< per block (split_work)
  /// Grains a cache line of a per-grain array holds (8 doubles; 4 Vec2, 2 poses: whole lines too).
  static constexpr std::int64_t kGrainLine = 8;
  std::int64_t split_unit = 1;  ///< the blocks' boundaries are multiples of this (split_work)
  std::vector<ThreadTally> tally;

  /// The force loops' work, one block per thread (owner computes): block t is the grains
  /// [grain_split[t], grain_split[t+1]) and the candidate pairs whose first grain is one of them,
  /// [pair_split[t], pair_split[t+1]) (the keys are sorted). A thread writes the same grains' and
  /// pairs' data step after step, so that they stay in its core's cache; only pairs across a block
  /// boundary read the other core's. On a VM whose two vCPUs sit far apart a cache line takes
  /// 70–250 ns between them (`bench step`), and work handed out as the threads asked moved most
  /// of the pair data every step. The boundaries are whole cache lines of grains (split_unit) and
  /// move a line at a time towards equal busy times (measured: a vCPU the host slows gets less).
  /// No result depends on the split.
  std::vector<std::int64_t> grain_split, pair_split;
  int team_size = 1;  ///< threads the last force loops ran on
  struct Busy {
    double seconds = 0.0;  ///< its thread's busy time, summed over the steps since its boundaries moved
    int steps = 0;
  };
  std::vector<Busy> busy;  ///< per block
  void split_work();       ///< even blocks for `threads`, when their count changed; pair_split from the keys
  void balance_work();     ///< a boundary a line of grains, from the threads' busy times since its last move
  void pair_first(std::size_t b);  ///< pair_split[b] from grain_split[b]
  /// Whether block b's thread walks its grains and pairs from the last to the first: the even
  /// blocks that have a block above. A core's prefetchers run on past the last line a loop reads;
  /// walking up to the boundary, the thread below took the first lines of the block above into
  /// its cache at every pass, and the owner's next write to each waited for the line to come back
  /// (200–250 ns with the vCPUs far apart; line_vector.h). Walking down, it leaves them alone; the
  /// thread above walks up, away from it. No result depends on the order.
  bool walks_down(std::size_t b) const { return b % 2 == 0 && b + 2 < grain_split.size(); }

  std::optional<Failure> failure;
  /// Of a vector of `size` entries, those save() writes (a contact, a memory), by index; the
  /// others are written as nothing, so any value stands for them.
  /// Kept in parts, one per block of the copy, each filled by one thread (a part a cache line of
  /// its own: two threads appending to neighbouring vectors would pass it back and forth).
  template <class T>
  struct Sparse {
    struct alignas(64) Part {
      std::vector<std::uint32_t> at;
      std::vector<T> value;
    };
    std::size_t size = 0;
    std::vector<Part> parts;
    void clear(std::size_t n, std::size_t part_count) {
      size = n;
      parts.resize(part_count);
      for (Part& p : parts) p.at.clear(), p.value.clear();
    }
    void keep(std::size_t part, std::size_t i, const T& v) {
      parts[part].at.push_back(static_cast<std::uint32_t>(i)), parts[part].value.push_back(v);
    }
    /// The vector with the kept entries and T{} elsewhere.
    template <class Vector>
    void put_back(Vector& live) const {
      live.assign(size, T{});
      for (const Part& p : parts)
        for (std::size_t k = 0; k < p.at.size(); ++k) live[p.at[k]] = p.value[k];
    }
  };
  /// The state at the last passed health check: copies of what save() reads of it, so that
  /// sealed_last_good() writes the bytes save() would have written then. A check copies arrays
  /// (memcpy) instead of writing checkpoint bytes: the bytes, written on one thread while the
  /// others waited, took 2 % of bench step's time. The copies are made a block at a time
  /// (keep_last_good_block), each by the thread that owns the block in World::advance's team.
  struct LastGood {
    bool taken = false;
    std::int64_t step = 0;
    GrainState g;
    std::array<WallDof, kWallCount> wall{};
    std::optional<Vec2> gravity;
    detail::LineVector<ContactMemory> memory;
    std::vector<std::uint64_t> keys;  ///< the neighbour list's, which memory and pair_out follow
    detail::LineVector<Pose> pose;
    std::array<double, kWallCount> wall_contact_force{};
    // Only the contacts and memories save() writes: the wall slots of grains touching a wall
    // (wall_hit), the pairs with an area. Copied whole, pair_out and wall_out were 225 of the 341 KB
    // a check copied in `bench step`'s sample (1 399 pairs of 88 bytes then, 1 600 wall slots of 64; its
    // walls have no friction, so no wall memory).
    Sparse<PairOut> pair_out;
    Sparse<WallOut> wall_out;
    Sparse<ContactMemory> wall_memory;
  };
  LastGood last_good;
  /// The current state into last_good: keep_last_good_shared (the step, the walls, the sizes) and
  /// then keep_last_good_block for every block of grains and pairs, with a part of the sparse
  /// copies each (keep_last_good_parts). A health check that passes takes the shared part and
  /// leaves the blocks pending (keep_pending) in World::advance's team, whose threads copy them at
  /// the start of the next step, each its own blocks, which it alone changes next; elsewhere it
  /// copies them at once.
  void keep_last_good();
  void keep_last_good_shared();
  void keep_last_good_blocks();  ///< every block on the calling thread, one part
  void keep_last_good_parts(std::size_t parts);
  void keep_last_good_block(Range grains, Range pairs, std::size_t part);
  bool keep_pending = false;
  bool in_team = false;  ///< in advance_team's region (read by thread 0)
  /// Per grain, ½ (m v² + I ω²) after the correction of a step that ends with a health check
  /// (each thread its own grains); the check sums them in grain order.
  detail::LineVector<double> ke_term;
  std::int64_t tested_at = -1;  ///< the step whose grains forces_body tested (ke_term, non_finite)
  void test_grains(Range grains, ThreadTally& mine);  ///< ke_term, and the first non-finite grain
  /// The last good state as checkpoint bytes (empty before the first health check).
  std::vector<std::uint8_t> sealed_last_good() const;
  StepProfile profile;

  const ConvexPolygon& shape_of(std::uint32_t i) const { return scene.grains[i].shape; }
  bool is_stress_wall(int k) const { return has_wall[k] && scene.walls[k]->mode == WallMode::kStress; }

  // The pipeline (step.cpp).
  /// One step is predict_walls(), then evaluate_forces(dt, true), then correct_walls(). With
  /// `advance` set, evaluate_forces also predicts each thread's grains first (and checks the
  /// neighbour list, rebuilding it when stale) and corrects them after their forces, in its one
  /// parallel region: each thread's grains are its own from one step to the next.
  void predict_walls();
  void predict_grains(Range grains);
  void evaluate_forces(double dt_memory, bool advance = false);  ///< contacts + walls + loads → acc_new
  /// evaluate_forces in three parts: forces_begin and forces_end on one thread, forces_body on each
  /// thread t of a team of `team` between them (advance_team keeps one team for many steps).
  struct ForcePass {
    double dt_memory = 0.0;
    bool advance = false;
    Clock::time_point t0{}, t_poses{}, t_contacts{}, t_correct{}, t_end{};  ///< thread 0's phase clock
    double wait_poses = 0.0, wait_sums = 0.0;  ///< thread 0's time at the two barriers
    double rebuild_seconds = 0.0;
    bool keep = false;  ///< the last check's blocks are pending: each thread copies its own first
  };
  void forces_begin(ForcePass& pass);
  void forces_body(ForcePass& pass, detail::SpinBarrier& barrier, int& sense, int t, int team);
  void forces_end(const ForcePass& pass);
  /// World::step's parts around evaluate_forces: step_end corrects the walls, counts the step and
  /// checks the state's health (false, restored to the last good state, when it fails).
  void step_begin();
  bool step_end();
  /// `steps` steps with one team of `threads` threads for all of them: the force loops' threads
  /// wait at a spin barrier while thread 0 runs a step's serial parts, instead of a region a step.
  bool advance_team(std::int64_t steps, const std::function<bool()>& after_each);
  void correct_grains(Range grains);
  void correct_walls();
  bool check_health();
  void update_planes();
  void rebuild_neighbours();  ///< rebuild and carry memory over by key
  void gear_startup();        ///< Gear-5's higher derivatives at t = 0 (world.cpp)

  // Checkpoint helpers (checkpoint.cpp).
  /// The whole state as checkpoint bytes; without `seal` the trailing checksum is zero.
  std::vector<std::uint8_t> save(bool seal = true) const;
  Result<bool> restore(std::span<const std::uint8_t> bytes);
  std::uint64_t hash() const;

  TimeStepAdvice dt_advice() const;  ///< World::time_step_advice
  double dt_recommended() const;
  /// "likely cause: …" of a failure: the initial state at step 0; else the time step when it is
  /// above dt_recommended(), and `other` (may be empty) besides or instead.
  std::string likely_cause(const char* other) const;
};

/// f(i) for each index of `r`, from its last to its first when r.down (World::Impl::walks_down).
template <class F>
inline void each_index(World::Impl::Range r, F&& f) {
  if (r.down) {
    for (auto i = r.end; i-- > r.begin;) f(i);
  } else {
    for (auto i = r.begin; i < r.end; ++i) f(i);
  }
}

/// live[r] copied into the same indices of kept, walked the way r says (walks_down).
template <class Live, class Kept>
inline void copy_range(const Live& live, Kept& kept, World::Impl::Range r) {
  if (r.down)
    std::copy_backward(live.begin() + r.begin, live.begin() + r.end, kept.begin() + r.end);
  else
    std::copy(live.begin() + r.begin, live.begin() + r.end, kept.begin() + r.begin);
}

/// Picks the kernel instantiations for the scene's effects (step.cpp).
void choose_kernels(World::Impl& w);

/// Writes the checksum of checkpoint bytes made by save(false) (idempotent).
void seal_checkpoint(std::vector<std::uint8_t>& bytes);

}  // namespace ratchet
