// The step as an explicit pipeline: predict → neighbours → contacts → walls → correct.
//
// [SECTION] index
//   kernels     the grain–grain and grain–wall contact loops, one instantiation per set of effects
//   pipeline    predict, neighbours, evaluate_forces, correct
//   health      non-finite values, runaway kinetic energy, contacts deeper than the model allows
//
// Determinism: every loop writes only its own slots (a pair's PairOut, a grain's accelerations);
// sums over contacts run per grain over its pairs in key order, and the wall sums run serially
// over grains, so the result is bitwise the same for any thread count.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <sstream>

#include "geometry/overlap_internal.h"
#include "ratchet/sim/integrate/gear5.h"
#include "ratchet/sim/integrate/verlet.h"
#include "world/gear_arrays.h"
#include "world/rotations.h"
#include "world/spin_barrier.h"
#include "world/world_impl.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace ratchet {

namespace {

// [SECTION] kernels

/// The index of the calling thread in the force loops' parallel region (0 without OpenMP).
int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
int team_threads() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

/// The predicted poses (a sine and cosine per grain: most of the time predict used to take), and
/// each grain's odometer advanced by how far its points can have moved since the last force loops:
/// |Δr|₁ + R (|Δcos θ| + |Δsin θ|) ≥ |Δr| + R |Δq| ≥ the displacement of any point within the
/// bounding radius R (rotation moves a point at distance ρ ≤ R by ρ |Δq|). After a neighbour-list
/// build the odometers start again from these poses.
void poses_and_travel(World::Impl& w, World::Impl::Range grains) {
  const bool reset = w.travel_reset;
  // The rotations of this many grains at a time, on the stack; walking down, a line of angles at a
  // time, so that no run of ascending lines ends at the block's top.
  constexpr std::int64_t kChunk = 64;
  const std::int64_t chunk = grains.down ? World::Impl::kGrainLine : kChunk;
  Rot q[kChunk];
  auto pose_of = [&](std::int64_t first, std::int64_t k) {
    const auto i = static_cast<std::size_t>(first + k);
    const Pose now{w.g.x[i], q[k]};
    w.pose[i] = now;
    Pose& seen = w.travel_pose[i];
    if (reset) seen = now;
    w.travel[i] += std::abs(now.r.x() - seen.r.x()) + std::abs(now.r.y() - seen.r.y()) +
                   w.radius[i] * (std::abs(now.q.c - seen.q.c) + std::abs(now.q.s - seen.q.s));
    seen = now;
  };
  const auto count_of = [&](std::int64_t first) { return std::min(chunk, grains.end - first); };
  if (grains.down) {
    // The chunks from the top (lines: the blocks' boundaries are whole lines); the top one may be
    // short.
    const std::int64_t span = grains.end - grains.begin;
    for (auto first = grains.begin + (span - 1) / chunk * chunk; span > 0 && first >= grains.begin;
         first -= chunk) {
      const auto count = count_of(first);
      detail::rotations(w.g.th.data() + first, static_cast<std::size_t>(count), q);
      for (auto k = count; k-- > 0;) pose_of(first, k);
    }
    return;
  }
  for (auto first = grains.begin; first < grains.end; first += chunk) {
    const auto count = count_of(first);
    detail::rotations(w.g.th.data() + first, static_cast<std::size_t>(count), q);
    for (std::int64_t k = 0; k < count; ++k) pose_of(first, k);
  }
}

/// Grain–grain contacts. Per overlapping pair (FLOPS: the overlap, ~1500 instructions, dominates;
/// the law adds ~40).
template <bool kFriction, bool kViscous>
void contact_loop(World::Impl& w, double dt_memory, World::Impl::Range pairs, ThreadTally& tally) {
  const ContactLaw<kFriction, kViscous> law{w.params};
  const double max_fraction = w.scene.health.max_overlap_fraction;
  const bool cache = w.apart_cache;
  const std::int64_t step = w.step;
  // The arrays as local pointers: through `w` the compiler reloaded each one after every store
  // into a pair's slots, which it could not prove apart from the vectors' own pointers.
  const std::uint64_t* const keys = w.nl.keys.data();
  World::Impl::Apart* const apart_p = w.apart.data();
  const double* const travel = w.travel.data();
  const Pose* const pose = w.pose.data();
  const double* const radius = w.radius.data();
  const double* const area = w.area.data();
  const Vec2* const vel = w.vel.data();
  const double* const omega = w.omega.data();
  const World::Impl::PairConst* const pair_const = w.pair_const.data();
  PairOut* const pair_out = w.pair_out.data();
  ContactMemory* const memory = w.memory.data();
  const GrainDef* const grain = w.scene.grains.data();
  const bool small_avx2 = w.small_pairs_avx2;
  const bool record_ended = w.record_ended;
  std::int64_t active = 0, skipped = 0;
  std::int64_t bad = std::numeric_limits<std::int64_t>::max();
  // The thread's own block of pairs (World::Impl::pair_split). Each pair's slots are its own and
  // the tallies do not depend on order, so the split changes no result, nor does the batching:
  // the pairs not proven apart are taken kBatch at a time, their overlaps first — small pairs two
  // at a time (overlap_two_avx2_small, whose stages interleave the two pairs' chains of dependent
  // operations: less time a pair than one pair a call) — then each pair's law in turn. A block
  // that walks down (World::Impl::walks_down) takes its pairs from the last.
  constexpr int kBatch = 16;
  std::int64_t need[kBatch];
  const bool down = pairs.down;
  const std::int64_t step_by = down ? -1 : 1;
  auto more = [&](std::int64_t p) { return down ? p >= pairs.begin : p < pairs.end; };
  for (std::int64_t next = down ? pairs.end - 1 : pairs.begin; more(next);) {
    int m = 0;
    for (; more(next) && m < kBatch; next += step_by) {
      const std::int64_t p = next;
      const std::uint32_t i = detail::key_first(keys[p]), j = detail::key_second(keys[p]);
      if (travel[i] + travel[j] < apart_p[p].limit) {  // still proven apart: nothing to compute or write
        ++skipped;
        continue;
      }
      need[m++] = p;
    }
    Overlap ov[kBatch];  // default Overlaps (separate), as the overlap paths take them
    int waiting = -1;    // a small pair's index in `need`, waiting for a second one
    for (int k = 0; k < m; ++k) {
      const std::int64_t p = need[k];
      const std::uint32_t i = detail::key_first(keys[p]), j = detail::key_second(keys[p]);
      const Vec2 rij = pose[i].r - pose[j].r;
      const double reach = radius[i] + radius[j];
      if (!(rij.squaredNorm() < reach * reach)) continue;  // apart: ov[k] stays separate
      const ConvexPolygon &a = grain[i].shape, &b = grain[j].shape;
      if (!(small_avx2 && a.size() <= 8 && b.size() <= 8)) {
        ov[k] = overlap(a, pose[i], b, pose[j]);
        continue;
      }
      if (waiting < 0) {
        waiting = k;
        continue;
      }
      const std::int64_t q = need[waiting];
      const std::uint32_t qi = detail::key_first(keys[q]), qj = detail::key_second(keys[q]);
      overlap_detail::overlap_two_avx2_small(grain[qi].shape, pose[qi], grain[qj].shape, pose[qj], a, pose[i],
                                             b, pose[j], ov[waiting], ov[k]);
      waiting = -1;
    }
    if (waiting >= 0) {
      const std::int64_t q = need[waiting];
      const std::uint32_t qi = detail::key_first(keys[q]), qj = detail::key_second(keys[q]);
      overlap_detail::overlap_avx2(grain[qi].shape, pose[qi], grain[qj].shape, pose[qj], ov[waiting]);
    }

    for (int k = 0; k < m; ++k) {
      const std::int64_t p = need[k];
      const std::uint32_t i = detail::key_first(keys[p]), j = detail::key_second(keys[p]);
      World::Impl::Apart& apart = apart_p[p];
      const double travelled = travel[i] + travel[j];
      PairOut& out = pair_out[p];
      const Vec2 rij = pose[i].r - pose[j].r;
      const Overlap& o = ov[k];
      if (!o.normal_is_reliable() && o.kind != OverlapKind::kDegenerate &&
          o.kind != OverlapKind::kContainment) {
        // Separate or touching: no force, and the contact's memory is dropped. Most candidate
        // pairs stay apart step after step: a slot already clear is only read, not written again.
        if (out.area != 0.0) out = PairOut{};  // a written slot has area > 0
        if constexpr (kFriction)
          if (!memory[p].is_zero()) {
            memory[p] = ContactMemory{};
            if (record_ended) tally.ended.push_back(keys[p]);
          }
        // A pair within reach but apart: how long it surely stays so. Not sought again for a
        // while where it would not last (a clearance smaller than a few steps' motion).
        // (A look that found no clearance waits 8 steps; a bound that lasted under 4 is not
        // renewed at once but counts as such a look.)
        const bool expired = apart.limit != 0.0;
        if (cache && o.kind == OverlapKind::kSeparate && (expired || step - apart.since >= 8)) {
          const bool look = !expired || step - apart.since >= 4;
          const double gap = look ? separation_bound(grain[i].shape, pose[i], grain[j].shape, pose[j]) : 0.0;
          // The odometers are sums of positive terms, each rounded: 0.999 of the clearance leaves
          // room for their rounding over any feasible run.
          apart.limit = gap > 0.0 ? travelled + 0.999 * gap : 0.0;
          apart.since = step;
        }
        continue;
      }
      if (o.kind == OverlapKind::kContainment || o.area > max_fraction * std::min(area[i], area[j]))
        bad = std::min(bad, p);
      ++active;
      ContactState s;
      s.normal = o.normal;
      s.tangent = o.tangent;
      s.area = o.area;
      s.inv_length = pair_const[p].inv_length;
      s.reduced_mass = pair_const[p].reduced_mass;
      const Vec2 cj = o.centroid + rij;  // contact point relative to j's centroid
      s.velocity = vel[i] + omega[i] * perp(o.centroid) - vel[j] - omega[j] * perp(cj);
      ContactMemory scratch;
      ContactMemory& mem = kFriction ? memory[p] : scratch;
      const ContactForce f = law(s, dt_memory, mem);
      out.force = f.force;
      out.point = o.centroid;
      out.normal = o.normal;
      out.torque_i = cross(o.centroid, f.force);
      out.torque_j = -cross(cj, f.force);
      out.fn = f.fn;
      out.ft = f.ft;
      out.area = o.area;
    }
  }
  tally.active += active;
  tally.skipped += skipped;
  tally.bad_pair = std::min(tally.bad_pair, bad);
}

/// Grain–wall contacts: each grain against each wall it can reach. One slot per grain and wall.
template <bool kWallFriction, bool kViscous>
void wall_loop(World::Impl& w, double dt_memory, World::Impl::Range grains, ThreadTally& tally,
               WallTerms& terms) {
  terms.terms.clear();
  const double max_fraction = w.scene.health.max_overlap_fraction;
  std::int64_t bad = std::numeric_limits<std::int64_t>::max();
  const double wall_travel = w.wall_travel;  // advanced by evaluate_forces before the loops
  const bool cache = w.apart_cache;
  each_index(grains, [&](std::int64_t grain) {
    const auto i = static_cast<int>(grain);
    // A grain proven clear of every wall until it and the walls have moved its clearance: its
    // slots are clear already (as for pairs proven apart, nothing is computed or written).
    const double travelled = w.travel[i] + wall_travel;
    if (travelled < w.wall_apart[i]) return;
    double clearance = std::numeric_limits<double>::infinity();  // the least, over the walls
    unsigned hit = 0;
    for (int k = 0; k < kWallCount; ++k) {
      const auto slot = static_cast<std::size_t>(i) * kWallCount + k;
      WallOut& out = w.wall_out[slot];
      if (!w.has_wall[k]) continue;
      // Apart: no force, and the memory is dropped; as for pairs, only a written slot is cleared.
      auto clear = [&] {
        if (out.area != 0.0) out = WallOut{};
        if constexpr (kWallFriction)
          if (!w.wall_memory[slot].is_zero()) {
            w.wall_memory[slot] = ContactMemory{};
            // The key of a grain–wall contact: (i << 32) | (uint32) (−1 − side), as frame.h's pair_key.
            if (w.record_ended)
              tally.ended.push_back(std::uint64_t{static_cast<std::uint32_t>(i)} << 32 |
                                    static_cast<std::uint32_t>(-1 - k));
          }
      };
      const HalfPlane& plane = w.plane[k];
      const double reach = plane.normal.dot(w.pose[i].r) - plane.offset;  // the centre's distance
      if (!(reach < w.radius[i])) {  // out of reach (no Overlap to build)
        clear();
        clearance = std::min(clearance, reach - w.radius[i]);
        continue;
      }
      clearance = -1.0;  // within reach of this wall
      const Overlap o = overlap(w.shape_of(i), w.pose[i], plane);
      if (!(o.area > 0.0) || o.kind == OverlapKind::kTouching || o.kind == OverlapKind::kSeparate) {
        clear();
        continue;
      }
      if (o.kind == OverlapKind::kContainment || o.area > max_fraction * w.area[i])
        bad = std::min<std::int64_t>(bad, static_cast<std::int64_t>(slot));
      const WallDof& wd = w.wall[k];
      const bool stress = w.is_stress_wall(k);
      const double wall_mass = w.scene.walls[k]->mass;
      ContactState s;
      s.normal = o.normal;
      s.tangent = o.tangent;
      s.area = o.area;
      s.inv_length = 1.0 / characteristic_length_wall(w.req[i]);
      s.reduced_mass = stress ? w.mass[i] * wall_mass / (w.mass[i] + wall_mass) : w.mass[i];
      s.velocity = w.vel[i] + w.omega[i] * perp(o.centroid) - wd.v * wall_axis(k);
      // With wall friction in the scene, a wall of its own with μ = 0 still takes the frictionless
      // law: no tangential memory, no slip, not sliding (the μ = 0 law would keep a spring clamped
      // at 0 and count every step as sliding, ξ_total growing).
      ContactMemory scratch;
      const ContactForce f =
          kWallFriction && w.wall_params[k].mu > 0.0
              ? ContactLaw<kWallFriction, kViscous>{w.wall_params[k]}(s, dt_memory, w.wall_memory[slot])
              : ContactLaw<false, kViscous>{w.wall_params[k]}(s, dt_memory, scratch);
      out.force = f.force;
      out.point = o.centroid;
      out.torque = cross(o.centroid, f.force);
      out.fn = f.fn;
      out.ft = f.ft;
      out.area = o.area;
      hit |= 1u << k;
      terms.terms.push_back({k, out.force.dot(wall_axis(k))});
    }
    w.wall_hit[i] = static_cast<std::uint8_t>(hit);
    // Clear of every wall: the circle's clearance less 1e-12 of the distances for rounding (the
    // test above computes n·r − c to within a few units of roundoff of |r| + |c|), and 0.999 of it
    // for the odometers' own rounding, as for pairs.
    w.wall_apart[i] = 0.0;
    if (!cache || !(clearance > 0.0) || clearance == std::numeric_limits<double>::infinity()) return;
    const double margin = 1e-12 * (std::abs(w.pose[i].r.x()) + std::abs(w.pose[i].r.y()) + w.radius[i] +
                                   std::abs(w.plane[0].offset) + std::abs(w.plane[1].offset) +
                                   std::abs(w.plane[2].offset) + std::abs(w.plane[3].offset));
    if (clearance > margin) w.wall_apart[i] = travelled + 0.999 * (clearance - margin);
  });
  // The terms in grain order whichever way the block was walked: forces_end sums them in order.
  if (grains.down) std::reverse(terms.terms.begin(), terms.terms.end());
  tally.bad_wall = std::min(tally.bad_wall, bad);
}

}  // namespace

void choose_kernels(World::Impl& w) {
  // Effects are template switches: no per-contact branch on friction or viscosity.
  if (w.friction)
    w.contact_kernel = w.viscous ? &contact_loop<true, true> : &contact_loop<true, false>;
  else
    w.contact_kernel = w.viscous ? &contact_loop<false, true> : &contact_loop<false, false>;
  if (w.wall_friction)
    w.wall_kernel = w.viscous ? &wall_loop<true, true> : &wall_loop<true, false>;
  else
    w.wall_kernel = w.viscous ? &wall_loop<false, true> : &wall_loop<false, false>;
}

// [SECTION] pipeline

void World::Impl::update_planes() {
  // Solid half-planes {normal·x ≤ offset}, normals into the box.
  plane[0] = {Vec2(0.0, 1.0), wall[0].x};
  plane[1] = {Vec2(0.0, -1.0), -wall[1].x};
  plane[2] = {Vec2(1.0, 0.0), wall[2].x};
  plane[3] = {Vec2(-1.0, 0.0), -wall[3].x};
}

namespace {

// Gear-5 on arrays of m doubles (an array of Vec2 is 2n of them): detail::gear_predict_all and
// gear_correct_all (gear_arrays.cpp), the same bits as one gear5 call per element.
double* flat(detail::LineVector<Vec2>& v) {
  return v.empty() ? nullptr : v.front().data();
}

}  // namespace

void World::Impl::predict_grains(Range grains) {
  const double h = scene.dt;
  const auto lo = static_cast<std::size_t>(grains.begin),
             m = static_cast<std::size_t>(grains.end - grains.begin);
  const bool down = grains.down;
  if (gear) {
    const gear5::Predictor pred(h);
    detail::gear_predict_all(flat(g.x) + 2 * lo, flat(g.v) + 2 * lo, flat(g.a) + 2 * lo, flat(g.b) + 2 * lo,
                             flat(g.c) + 2 * lo, flat(g.d) + 2 * lo, 2 * m, down, pred);
    detail::gear_predict_all(g.th.data() + lo, g.w.data() + lo, g.al.data() + lo, g.tb.data() + lo,
                             g.tc.data() + lo, g.td.data() + lo, m, down, pred);
    copy_range(g.v, vel, grains);
    copy_range(g.w, omega, grains);
  } else {
    each_index(grains, [&](std::int64_t i) {
      vel[i] = verlet::predict(g.x[i], g.v[i], g.a[i], h);
      omega[i] = verlet::predict(g.th[i], g.w[i], g.al[i], h);
    });
  }
}

void World::Impl::predict_walls() {
  const double h = scene.dt;
  // (The poses are computed from g.x and g.th by the force loops, on all threads.)
  const double t_next = static_cast<double>(step + 1) * h;
  for (int k = 0; k < kWallCount; ++k) {
    if (!has_wall[k]) continue;
    WallDof& d = wall[k];
    switch (scene.walls[k]->mode) {
      case WallMode::kFixed:
        break;
      case WallMode::kVelocity:
        d.x = scene.walls[k]->position + d.v * t_next;
        break;
      case WallMode::kStress:
        if (gear)
          gear5::predict(d.x, d.v, d.a, d.b, d.c, d.d, h);
        else {
          // The wall's predicted velocity is kept in v for the contact loop; the half-step
          // velocity is recovered in correct().
          d.v = verlet::predict(d.x, d.v, d.a, h);
        }
        break;
    }
  }
  update_planes();
}

void World::Impl::rebuild_neighbours() {
  // Carry the memory of every pair that stays a candidate over to its new slot (both lists sorted).
  std::vector<std::uint64_t> old_keys;
  detail::LineVector<ContactMemory> old_memory;
  if (friction) old_keys = nl.keys, old_memory = std::move(memory);
  nl.build(g.x, radius);  // the (predicted) centroids
  pair_out.assign(nl.keys.size(), PairOut{});
  // The slots are new: no pair is proven apart, and the odometers start again from here.
  apart.assign(nl.keys.size(), Apart{});
  travel.assign(static_cast<std::size_t>(n), 0.0);
  travel_pose.resize(static_cast<std::size_t>(n));
  travel_reset = true;  // from the poses of the next force loops
  wall_apart.assign(static_cast<std::size_t>(n), 0.0);
  wall_travel = 0.0;
  for (int k = 0; k < kWallCount; ++k) wall_seen[k] = plane[k].offset;
  pair_const.resize(nl.keys.size());
  for (std::size_t p = 0; p < nl.keys.size(); ++p) {
    const std::uint32_t i = detail::key_first(nl.keys[p]), j = detail::key_second(nl.keys[p]);
    pair_const[p] = {1.0 / characteristic_length(req[i], req[j]), mass[i] * mass[j] / (mass[i] + mass[j])};
  }
  if (friction) {
    memory.assign(nl.keys.size(), ContactMemory{});
    std::size_t o = 0;
    for (std::size_t p = 0; p < nl.keys.size() && o < old_keys.size(); ++p) {
      while (o < old_keys.size() && old_keys[o] < nl.keys[p]) ++o;
      if (o < old_keys.size() && old_keys[o] == nl.keys[p]) memory[p] = old_memory[o];
    }
  }
  ++profile.rebuilds;
}

void World::Impl::split_work() {
  const auto blocks = static_cast<std::size_t>(std::max(1, std::min(threads, n)));
  wall_terms.resize(blocks);
  if (grain_split.size() != blocks + 1) {
    grain_split.resize(blocks + 1);
    // Whole cache lines of the per-grain arrays a block (kGrainLine grains) where each block can
    // have two: no line then holds two threads' grains (line_vector.h).
    split_unit = n >= 2 * kGrainLine * static_cast<std::int64_t>(blocks) ? kGrainLine : 1;
    for (std::size_t b = 0; b <= blocks; ++b) {
      const std::int64_t even = static_cast<std::int64_t>(b) * n / static_cast<std::int64_t>(blocks);
      grain_split[b] = b == blocks ? n : (even + split_unit / 2) / split_unit * split_unit;
    }
  }
  // From the list every step (nl.first, the keys' offsets by first grain): it may have been
  // rebuilt or restored.
  pair_split.resize(blocks + 1);
  for (std::size_t b = 0; b <= blocks; ++b) pair_first(b);
}

void World::Impl::pair_first(std::size_t b) {
  pair_split[b] = nl.first[static_cast<std::size_t>(grain_split[b])];
}

void World::Impl::balance_work() {
  // Each boundary moves a grain (a line of them, split_unit) towards the block whose thread was
  // less busy, when the mean busy times since its last move differ by more than a move would
  // change them (at least 3 %): the threads then reach the sums' barrier together, whatever a
  // block's pairs cost and however fast each core runs for a while. A boundary is judged on 8 or
  // more steps after it moved (a running mean judged at once kept moving it for steps after the
  // split was right, and back: hundreds of lines of grains across the cores), on at most 64. The
  // timings move only the split, never a result.
  const std::size_t blocks = grain_split.size() - 1;
  if (blocks < 2 || team_size != static_cast<int>(blocks)) return;  // a thread a block
  if (busy.size() != blocks) busy.assign(blocks, Busy{});
  for (std::size_t b = 0; b < blocks; ++b) {
    Busy& m = busy[b];
    if (m.steps == 64) m.seconds *= 0.5, m.steps = 32;  // the older half forgotten
    m.seconds += tally[b].busy, ++m.steps;
  }
  const auto unit = static_cast<double>(split_unit);
  for (std::size_t b = 1; b < blocks; ++b) {
    Busy &lo = busy[b - 1], &hi = busy[b];
    if (lo.steps < 8 || hi.steps < 8) continue;
    const double before = lo.seconds / lo.steps, after = hi.seconds / hi.steps;
    const double size_lo = static_cast<double>(grain_split[b] - grain_split[b - 1]);
    const double size_hi = static_cast<double>(grain_split[b + 1] - grain_split[b]);
    const double band = 1.0 + std::max(0.03, 0.5 * unit * (1.0 / size_lo + 1.0 / size_hi));
    if (before > band * after && grain_split[b] - split_unit > grain_split[b - 1])
      grain_split[b] -= split_unit;
    else if (after > band * before && grain_split[b] + split_unit < grain_split[b + 1])
      grain_split[b] += split_unit;
    else
      continue;
    lo = Busy{}, hi = Busy{};
    pair_first(b);
  }
}

void World::Impl::forces_begin(ForcePass& pass) {
  // The walls' odometer: how far the wall lines have moved, all together, since the neighbour list
  // was built (a bound on any one wall's move). The grains' odometers are the force loops'.
  for (int k = 0; k < kWallCount; ++k) {
    wall_travel += std::abs(plane[k].offset - wall_seen[k]);
    wall_seen[k] = plane[k].offset;
  }
  tally.assign(static_cast<std::size_t>(threads), ThreadTally{});
  split_work();
  pass.rebuild_seconds = 0.0;
  pass.t0 = pass.t_poses = pass.t_contacts = pass.t_correct = pass.t_end = Clock::now();
  pass.wait_poses = pass.wait_sums = 0.0;
}

// All the per-step loops, run by each thread of a team on its own blocks: a parallel region costs
// a fork and a join (several us on a shared machine), and the poses, contacts, walls and sums used
// to take four. Each thread works on its own block (split_work); with a team smaller than asked
// for, it takes every team-th block. Barriers after the poses (the contacts read both grains'
// poses) and before the sums (they read every pair's and wall's forces); the walls need only the
// poses. The two are detail::SpinBarrier, not OpenMP's: 0.09 against 0.7-0.8 us each here.
// Thread 0 takes the phase times, of its own work.
//
// When the pass advances a step, each thread first predicts its own grains and measures how far
// they moved since the neighbour list was built; after the poses' barrier every thread reads the
// same maxima and so takes the same decision, and a stale list is rebuilt by one thread while the
// others wait (the poses already computed stay right; the odometers start again as after a rebuild
// before them). After the sums each thread corrects its grains.
void World::Impl::forces_body(ForcePass& pass, detail::SpinBarrier& barrier, int& sense, const int t,
                              const int team) {
  const double dt_memory = pass.dt_memory;
  const bool advance = pass.advance;
  const Vec2 g_acc = gravity.value_or(Vec2::Zero());
  const bool has_gravity = gravity.has_value();
  const auto blocks = static_cast<int>(grain_split.size()) - 1;
  ThreadTally& mine = tally[static_cast<std::size_t>(t)];
  if (t == 0) team_size = team;
  // A barrier of the step; thread 0 times its wait there (one thread does not wait: no clock).
  auto wait = [&](double& seconds) {
    if (t != 0 || team == 1) return barrier.wait(sense);
    const auto t_wait = Clock::now();
    barrier.wait(sense);
    seconds = seconds_since(t_wait);
  };
  // This thread's blocks: every team-th from its own (one, when the team is as asked), each walked
  // the way walks_down says; `pairs` is the block's pairs, walked the same way.
  auto of_block = [&](const std::vector<std::int64_t>& split, int b) {
    return Range{split[b], split[b + 1], walks_down(static_cast<std::size_t>(b))};
  };
  auto pairs_of = [&](int b) { return of_block(pair_split, b); };
  auto each_block = [&](auto&& f) {
    for (int b = t; b < blocks; b += team) f(of_block(grain_split, b), b);
  };
  each_block([&](Range grains, int b) {
    // The last check's copy of this block, before this thread changes it (keep_last_good).
    if (pass.keep) keep_last_good_block(grains, pairs_of(b), static_cast<std::size_t>(b));
    if (advance) {
      predict_grains(grains);
      nl.farthest(g.x, static_cast<std::size_t>(grains.begin), static_cast<std::size_t>(grains.end),
                  grains.down, mine.moved);
    }
    poses_and_travel(*this, grains);
  });
  wait(pass.wait_poses);
  if (advance) {
    detail::NeighbourList::Farthest moved;
    for (int u = 0; u < team; ++u) {
      moved.add(tally[static_cast<std::size_t>(u)].moved.d1);
      moved.add(tally[static_cast<std::size_t>(u)].moved.d2);
    }
    if (nl.stale_after(g.x, moved)) {
#pragma omp single
      {
        const auto tr = Clock::now();
        rebuild_neighbours();  // g.x: the predicted centroids
        travel_reset = false;  // the poses loop has run: travel_pose holds this step's poses
        split_work();
        pass.rebuild_seconds = seconds_since(tr);
      }
    }
  }
  const auto t_mine = Clock::now();
  if (t == 0) pass.t_poses = t_mine;
  each_block([&](Range, int b) { contact_kernel(*this, dt_memory, pairs_of(b), mine); });
  if (t == 0) pass.t_contacts = Clock::now();
  each_block([&](Range grains, int b) {
    wall_kernel(*this, dt_memory, grains, mine, wall_terms[static_cast<std::size_t>(b)]);
  });
  mine.busy = seconds_since(t_mine);
  wait(pass.wait_sums);
  // Per grain: forces in key order, then the wall slots, then gravity.
  each_block([&](Range grains, int) {
    each_index(grains, [&](std::int64_t i) {
      Vec2 f = Vec2::Zero();
      double tau = 0.0;
      // Key order: the pairs (j, i) with j < i, then the pairs (i, k), whose slots are consecutive.
      for (std::uint32_t e = nl.second_offset[i]; e < nl.second_offset[i + 1]; ++e) {
        const PairOut& po = pair_out[nl.second[e]];
        f -= po.force, tau += po.torque_j;
      }
      for (std::uint32_t p = nl.first[i]; p < nl.first[i + 1]; ++p) {
        const PairOut& po = pair_out[p];
        f += po.force, tau += po.torque_i;
      }
      // The wall slots of a grain touching no wall hold +0 (wall_hit): adding four of them is
      // adding one, which is not reading them.
      if (wall_hit[i] == 0) {
        f += Vec2(0.0, 0.0);
        tau += 0.0;
      } else {
        for (int k = 0; k < kWallCount; ++k) {
          const WallOut& wo = wall_out[static_cast<std::size_t>(i) * kWallCount + k];
          f += wo.force;
          tau += wo.torque;
        }
      }
      acc_new[i] = f * inv_mass[i];
      if (has_gravity) acc_new[i] += g_acc;
      alpha_new[i] = tau * inv_inertia[i];
    });
  });
  if (t == 0) pass.t_correct = Clock::now();
  if (advance) {
    // A step that ends with a health check: each thread tests its own grains (check_health).
    const bool checking = (step + 1) % scene.health.check_every == 0;
    each_block([&](Range grains, int) {
      correct_grains(grains);
      if (checking) test_grains(grains, mine);
    });
    if (checking && t == 0) tested_at = step + 1;
  }
  if (t == 0) pass.t_end = Clock::now();
}

void World::Impl::evaluate_forces(double dt_memory, bool advance) {
  ForcePass pass{dt_memory, advance};
  forces_begin(pass);
  detail::SpinBarrier barrier;
  // One thread runs the loops without a region: even a team of one costs a fork and a join in
  // libgomp (about 1.5 us a step here).
  if (threads == 1) {
    int sense = 0;
    forces_body(pass, barrier, sense, 0, 1);
  } else {
#pragma omp parallel num_threads(threads)
    {
      int sense = 0;  // this thread's, for `barrier`
      const int team = team_threads();
      barrier.set_team(team);
      forces_body(pass, barrier, sense, thread_index(), team);
    }
  }
  forces_end(pass);
}

bool World::Impl::advance_team(const std::int64_t steps, const std::function<bool()>& after_each) {
  if (failure) return false;
  // Thread 0 runs each step's serial parts (the walls' prediction, the passes' begin and end, the
  // walls' correction and the health check) while the others wait at the barrier; the loops are
  // forces_body's, as in evaluate_forces. `go` is written by thread 0 only between the barrier that
  // ends a step and the one that starts the next, and read by the others after the latter.
  // An exception of the serial parts (an allocation failing) may not leave the region: it stops
  // the team and is thrown again after it, as World::step would have thrown it.
  ForcePass pass{scene.dt, true};
  detail::SpinBarrier barrier;
  bool go = false, healthy = true;
  std::exception_ptr thrown;
  in_team = true;
#pragma omp parallel num_threads(threads)
  {
    const int t = thread_index(), team = team_threads();
    barrier.set_team(team);
    int sense = 0;  // this thread's, for `barrier`
    for (std::int64_t s = 0;; ++s) {
      if (t == 0) {
        try {
          bool more = true;
          if (s > 0) {
            forces_end(pass);
            healthy = step_end();
            // The caller's work between steps, with the others waiting (step_end's state).
            if (healthy && after_each) more = after_each();
          }
          go = healthy && more && s < steps;
          if (go) {
            step_begin();
            forces_begin(pass);
            // A passed check's blocks: copied by their threads before they change them.
            pass.keep = keep_pending;
            if (keep_pending) keep_last_good_parts(grain_split.size() - 1), keep_pending = false;
          }
        } catch (...) {
          thrown = std::current_exception();
          go = false;
        }
      }
      barrier.wait(sense);
      if (!go) break;
      forces_body(pass, barrier, sense, t, team);
      barrier.wait(sense);
    }
  }
  in_team = false;
  if (keep_pending) keep_last_good_blocks();  // the last step's check passed: its copy, here
  if (thrown) std::rethrow_exception(thrown);
  return healthy;
}

void World::Impl::forces_end(const ForcePass& pass) {
  balance_work();
  travel_reset = false;
  ThreadTally sum;
  for (const ThreadTally& m : tally) {
    if (record_ended) ended.insert(ended.end(), m.ended.begin(), m.ended.end());
    sum.active += m.active, sum.skipped += m.skipped;
    sum.bad_pair = std::min(sum.bad_pair, m.bad_pair), sum.bad_wall = std::min(sum.bad_wall, m.bad_wall);
  }
  constexpr auto kNone = std::numeric_limits<std::int64_t>::max();
  active_pairs = sum.active;
  apart_skips = sum.skipped;
  bad_pair = sum.bad_pair == kNone ? -1 : sum.bad_pair;
  bad_wall = sum.bad_wall == kNone ? -1 : sum.bad_wall;
  const double correct_seconds = std::chrono::duration<double>(pass.t_end - pass.t_correct).count();
  // Thread 0's wait at the poses' barrier falls between t0 and t_poses, at the sums' barrier
  // between t_contacts and t_correct: counted apart, so that the phases are its own work.
  profile.waits += pass.wait_poses + pass.wait_sums;
  profile.predict +=
      std::chrono::duration<double>(pass.t_poses - pass.t0).count() - pass.rebuild_seconds - pass.wait_poses;
  profile.neighbours += pass.rebuild_seconds;
  profile.integrate += correct_seconds;
  profile.contacts += std::chrono::duration<double>(pass.t_contacts - pass.t_poses).count();
  profile.pair_checks += static_cast<std::int64_t>(nl.keys.size());
  profile.contact_updates += active_pairs;
  profile.pairs_apart += apart_skips;

  // Walls: the grains' reaction, serially over grains (fixed order), the applied load, damping.
  // Only the contacts are summed: the other slots hold +0 forces, and subtracting +0 leaves the
  // sum's bits as they are, so this is the sum over every grain in order. The blocks' terms, in
  // block order, are the contacts in grain order (each thread wrote its own; reading the wall slots
  // instead took a cache line from the other core for each contact of its grains).
  std::array<double, kWallCount> reaction{};  // along +axis, on the wall
  std::array<Vec2, kWallCount> axis;
  for (int k = 0; k < kWallCount; ++k) axis[k] = wall_axis(k);
  std::int64_t wall_contacts = 0;
  for (std::size_t b = 0; b + 1 < grain_split.size(); ++b) {
    for (const WallTerms::Term& term : wall_terms[b].terms) reaction[term.wall] -= term.along;
    wall_contacts += static_cast<std::int64_t>(wall_terms[b].terms.size());
  }
  for (int k = 0; k < kWallCount; ++k) {
    if (!has_wall[k]) continue;
    // Positive when the grains push the wall outwards (into the solid).
    wall_contact_force[k] = -reaction[k] * plane[k].normal.dot(axis[k]);
    if (scene.walls[k]->mode != WallMode::kStress) continue;
    const double length = k <= 1 ? wall[3].x - wall[2].x : wall[1].x - wall[0].x;
    const double applied = wall[k].stress * length * plane[k].normal.dot(axis[k]);  // into the box
    double force = reaction[k] + applied;
    if (viscous) force -= scene.walls[k]->mass * nu * wall[k].v;
    wall_acc_new[k] = force / scene.walls[k]->mass;
  }
  profile.wall_contacts += wall_contacts;
  profile.walls += seconds_since(pass.t_contacts) - correct_seconds - pass.wait_sums;
}

void World::Impl::correct_grains(Range grains) {
  const double h = scene.dt;
  const auto lo = static_cast<std::size_t>(grains.begin),
             m = static_cast<std::size_t>(grains.end - grains.begin);
  const bool down = grains.down;
  if (gear) {
    const gear5::Corrector cor(h);
    detail::gear_correct_all(flat(g.x) + 2 * lo, flat(g.v) + 2 * lo, flat(g.a) + 2 * lo, flat(g.b) + 2 * lo,
                             flat(g.c) + 2 * lo, flat(g.d) + 2 * lo, flat(acc_new) + 2 * lo, 2 * m, down,
                             cor);
    detail::gear_correct_all(g.th.data() + lo, g.w.data() + lo, g.al.data() + lo, g.tb.data() + lo,
                             g.tc.data() + lo, g.td.data() + lo, alpha_new.data() + lo, m, down, cor);
  } else {
    each_index(grains, [&](std::int64_t i) {
      verlet::correct(g.v[i], g.a[i], acc_new[i], h);
      verlet::correct(g.w[i], g.al[i], alpha_new[i], h);
    });
  }
}

void World::Impl::correct_walls() {
  const double h = scene.dt;
  const gear5::Corrector cor(h);
  for (int k = 0; k < kWallCount; ++k) {
    if (!is_stress_wall(k)) continue;
    WallDof& d = wall[k];
    if (gear) {
      cor.apply(d.x, d.v, d.a, d.b, d.c, d.d, wall_acc_new[k]);
    } else {
      d.v -= (h / 2.0) * d.a;  // back from the predicted velocity to the half step
      verlet::correct(d.v, d.a, wall_acc_new[k], h);
    }
  }
  update_planes();
}

// [SECTION] health

namespace {
std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}
}  // namespace

TimeStepAdvice World::Impl::dt_advice() const {
  // Three limits, each a fraction of a stability bound measured with this engine (README, The
  // engine: Stability), the least of them recommended.
  // Contacts: a grain's stiffest contact is a face contact along its longest edge e with a grain
  // like it, k = k_n e / L_c(R, R) (MODEL.md case 3's k_eff), and the top mode of a row of grains
  // joined by such springs is ω² = 4 k / m, an upper estimate. Gear-5 is stable to ω dt ≈ 0.35
  // for one contact: 0.35 / ω, which is 0.108 for paper_small's sample, where it settles at
  // dt = 0.125 and not at 0.156. Velocity Verlet is stable to ω dt < 2: 1 / ω.
  // Stress walls: the wall's mass M on the grains along it, ω² = (L / 2R̄) k_w / M with the
  // grain–wall contact's k_w = k_n ē / (4 R̄) (ē, R̄ the grains' means, L the box side).
  // Viscosity: a grain's rotation is damped at about 9 ν for a square (measured), and at
  // 9 ν (m R² / I) / (m R² / I)_square for a grain of equivalent radius R; Gear-5 is stable to a
  // damping rate × dt ≈ 0.15 (the lattice at ν = 0.5 settles at dt = 0.02, not at 0.03):
  // 0.1 / rate; Verlet to about 0.6 (settles at 0.1, not at 0.15): 0.4 / rate.
  const bool verlet = !gear;
  const double elastic = verlet ? 1.0 : 0.35, damped = verlet ? 0.4 : 0.1;
  TimeStepAdvice best{std::numeric_limits<double>::infinity(), "", -1};
  double edge_sum = 0.0, r_mean = 0.0;
  for (int i = 0; i < n; ++i) r_mean += req[i] / n;
  for (int i = 0; i < n; ++i) {
    const ConvexPolygon& shape = scene.grains[static_cast<std::size_t>(i)].shape;
    double e = 0.0;
    for (int k = 0; k < shape.size(); ++k)
      e = std::max(e, (shape.vertex((k + 1) % shape.size()) - shape.vertex(k)).norm());
    edge_sum += e;
    const double k_face = scene.kn * e / characteristic_length(req[i], r_mean);
    const double dt_i = elastic / std::sqrt(4.0 * k_face / mass[i]);
    if (dt_i < best.dt) best = {dt_i, "the stiffest contact, of grain " + std::to_string(i), i};
    if (viscous && nu > 0.0) {
      const double rate = 9.0 * nu * (mass[i] * req[i] * req[i] / inertia[i]) / (6.0 / M_PI);
      if (damped / rate < best.dt)
        best = {damped / rate,
                "viscosity nu = " + short_number(nu) + " on the rotation of grain " + std::to_string(i) +
                    (verlet ? "" : " with Gear-5"),
                i};
    }
  }
  if (n > 0) {
    const double e_mean = edge_sum / n;
    for (int k = 0; k < kWallCount; ++k) {
      if (!is_stress_wall(k)) continue;
      const double length = k <= 1 ? wall[3].x - wall[2].x : wall[1].x - wall[0].x;
      const double along = std::max(1.0, std::abs(length) / (2.0 * r_mean));
      const double k_wall = scene.kn * e_mean / characteristic_length_wall(r_mean);
      const double dt_w = elastic / std::sqrt(along * k_wall / scene.walls[k]->mass);
      if (dt_w < best.dt)
        best = {dt_w,
                std::string("the ") + to_string(static_cast<WallSide>(k)) + " wall's mass, " +
                    short_number(scene.walls[k]->mass),
                -1};
    }
  }
  return best;
}

double World::Impl::dt_recommended() const {
  return dt_advice().dt;
}

std::string World::Impl::likely_cause(const char* other) const {
  // Before any step the scene itself is the cause. After, the time step when it exceeds the
  // recommendation, else the other causes the caller names.
  if (step == 0)
    return "likely cause: the scene's initial state (before any step: the grains' positions, velocities and "
           "loads as given)";
  const TimeStepAdvice rec = dt_advice();
  char buf[480];
  if (!(scene.dt <= rec.dt))
    std::snprintf(buf, sizeof buf,
                  "likely cause: time step too large for %s: dt <= %.3g recommended, dt = %.3g%s%s",
                  rec.limit.c_str(), rec.dt, scene.dt, *other ? ", or " : "", other);
  else
    std::snprintf(buf, sizeof buf,
                  "likely cause: %s (the time step, dt = %.3g, is within the recommended dt <= %.3g)",
                  *other ? other : "initial velocities or loads too large for k_n", scene.dt, rec.dt);
  return buf;
}

void World::Impl::test_grains(Range grains, ThreadTally& mine) {
  // The first non-finite grain of the block, whichever way it is walked (the kinetic energy is
  // not summed once one is found).
  each_index(grains, [&](std::int64_t i) {
    const bool finite = std::isfinite(g.x[i].x()) && std::isfinite(g.x[i].y()) && std::isfinite(g.th[i]) &&
                        std::isfinite(g.v[i].x()) && std::isfinite(g.v[i].y()) && std::isfinite(g.w[i]);
    if (!finite) {
      mine.non_finite = std::min(mine.non_finite, i);
      return;
    }
    ke_term[i] = 0.5 * (mass[i] * g.v[i].squaredNorm() + inertia[i] * g.w[i] * g.w[i]);
  });
}

bool World::Impl::check_health() {
  // The message is built only on a failure: an ostringstream made every step cost more than the
  // checks themselves.
  auto fail = [&](auto&& explain) {
    std::ostringstream why;
    why << "step " << step << " (t = " << static_cast<double>(step) * scene.dt << "): ";
    explain(why);
    failure = Failure{step, why.str()};
    return false;
  };
  if (bad_pair >= 0) {
    return fail([&](std::ostream& why) {
      // The contact loop kept the first pair too deep; the message names the deepest (the first
      // of equals), which is where the trouble is worst, and how many more there are.
      const double limit = scene.health.max_overlap_fraction;
      auto fraction = [&](std::size_t p) {
        const std::uint32_t u = detail::key_first(nl.keys[p]), v = detail::key_second(nl.keys[p]);
        return pair_out[p].area / std::min(area[u], area[v]);
      };
      auto deepest = static_cast<std::size_t>(bad_pair);
      int too_deep = 0;
      for (std::size_t p = 0; p < nl.keys.size(); ++p) {
        const double f = fraction(p);
        too_deep += f > limit;
        if (f > fraction(deepest)) deepest = p;
      }
      const std::uint32_t i = detail::key_first(nl.keys[deepest]), j = detail::key_second(nl.keys[deepest]);
      const double frac = fraction(deepest);
      if (too_deep > 1) why << "of " << too_deep << " contacts deeper than the limit, the deepest: ";
      if (pair_out[deepest].area >= OverlapTolerance::kContainment * std::min(area[i], area[j])) {
        const bool i_inside = area[i] <= area[j];  // the smaller one (the first of equals)
        why << "grain " << (i_inside ? i : j) << " lies inside grain " << (i_inside ? j : i) << "; ";
      } else {
        why << "grains " << i << " and " << j << " overlap by " << frac * 100.0
            << " % of the smaller grain (limit " << scene.health.max_overlap_fraction * 100.0 << " %); ";
      }
      why << likely_cause("velocities or loads too large for k_n");
    });
  }
  if (bad_wall >= 0) {
    return fail([&](std::ostream& why) {
      // As for the pairs: the deepest grain–wall contact (the first of equals), and how many more.
      const double limit = scene.health.max_overlap_fraction;
      auto deepest = static_cast<std::size_t>(bad_wall);
      int too_deep = 0;
      for (std::size_t slot = 0; slot < wall_out.size(); ++slot) {
        const double f = wall_out[slot].area / area[slot / kWallCount];
        too_deep += f > limit;
        if (f > wall_out[deepest].area / area[deepest / kWallCount]) deepest = slot;
      }
      const auto i = deepest / kWallCount;
      const auto k = static_cast<WallSide>(deepest % kWallCount);
      if (too_deep > 1) why << "of " << too_deep << " grains deeper than the limit in a wall, the deepest: ";
      why << "grain " << i << " is " << wall_out[deepest].area / area[i] * 100.0 << " % into the "
          << to_string(k) << " wall (limit " << scene.health.max_overlap_fraction * 100.0 << " %); ";
      // What pushes a grain into this wall: its load, its motion, or (a fixed wall) the grains.
      std::string cause;
      switch (scene.walls[static_cast<int>(k)]->mode) {
        case WallMode::kStress:
          cause = "the wall's stress too large for k_n, or its mass too small";
          break;
        case WallMode::kVelocity:
          cause = "the wall moving too fast for k_n";
          break;
        case WallMode::kFixed:
          cause = gravity ? "gravity or the grains' velocities too large for k_n"
                          : "the grains' velocities or loads too large for k_n";
          break;
      }
      why << likely_cause(cause.c_str());
    });
  }
  if (step % scene.health.check_every != 0) return true;
  // The grains are tested by the threads that corrected them (forces_body; here, on a state no step
  // led to): the first non-finite one, and each grain's kinetic energy, summed here in grain order
  // whatever the thread count.
  std::int64_t first_bad = std::numeric_limits<std::int64_t>::max();
  if (tested_at == step) {
    for (const ThreadTally& m : tally) first_bad = std::min(first_bad, m.non_finite);
  } else {
    ThreadTally here;
    test_grains({0, n}, here);
    first_bad = here.non_finite;
  }
  if (first_bad < n) {
    return fail([&](std::ostream& why) {
      why << "grain " << first_bad << " has a non-finite position or velocity; " << likely_cause("");
    });
  }
  double ke = 0.0;
  for (int i = 0; i < n; ++i) ke += ke_term[static_cast<std::size_t>(i)];
  for (int k = 0; k < kWallCount; ++k) {
    if (has_wall[k] && !(std::isfinite(wall[k].x) && std::isfinite(wall[k].v))) {
      return fail([&](std::ostream& why) {
        why << "the " << to_string(static_cast<WallSide>(k)) << " wall has a non-finite position; "
            << likely_cause("the wall mass is too small");
      });
    }
  }
  // The limit is in k_n ℓ²: the energies here are in the scene's units, where k_n is scene.kn.
  if (ke / n > scene.health.max_kinetic_energy * scene.kn) {
    return fail([&](std::ostream& why) {
      int fastest = 0;
      for (int i = 1; i < n; ++i)
        if (g.v[i].squaredNorm() > g.v[fastest].squaredNorm()) fastest = i;
      // Before any step nothing has run away: the scene starts too fast.
      why << (step == 0 ? "kinetic energy " : "runaway kinetic energy, ") << ke / n / scene.kn
          << " k_n l^2 per grain (limit " << scene.health.max_kinetic_energy << "), fastest grain " << fastest
          << "; " << likely_cause("");
    });
  }
  keep_last_good_shared();
  if (!in_team) keep_last_good_blocks();  // World::advance's team: each thread at the next step
  return true;
}

}  // namespace ratchet
