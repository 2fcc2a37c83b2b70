// Checkpoints: the whole dynamical state as bytes (the app writes them atomically).
//
// Layout (little-endian, as the machine writes doubles):
//   "RATCHETC"  u32 format  u32 |version|  version  u64 scene hash      — header
//   i64 step  u32 grains  u8 gear  grain arrays  walls  memory  wall memory  — payload
//   u64 FNV-1a of everything before                                      — trailer
// Only contacts whose memory is not zero are stored, keyed by pair: the neighbour list is rebuilt
// on restore, which does not change the trajectory (results do not depend on the list).
#include <algorithm>
#include <cstring>
#include <string>

#include "world/world_impl.h"

#ifndef RATCHET_VERSION
#define RATCHET_VERSION "unknown"
#endif

namespace ratchet {

namespace {

constexpr char kMagic[8] = {'R', 'A', 'T', 'C', 'H', 'E', 'T', 'C'};
constexpr std::uint32_t kFormat = 3;  // 2: gravity switch; 3: the last step's reported contacts

std::uint64_t fnv1a(const std::uint8_t* p, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// Appends raw bytes. The buffer is sized once for the whole checkpoint and written through a
// cursor (with a resize per value, bench step's integrate phase took 8.5 instead of 7.8 us a step
// when health checks wrote checkpoint bytes), and whole arrays are copied at once (a
// std::vector<Vec2> is its doubles in order, the bytes put() of each element would write).
// finish() trims the buffer to what was written.
struct Writer {
  std::vector<std::uint8_t>& out;
  std::size_t at = 0;
  void raw(const void* p, std::size_t n) {
    if (at + n > out.size()) out.resize(std::max(2 * out.size(), at + n));  // (the estimate fell short)
    std::memcpy(out.data() + at, p, n);
    at += n;
  }
  void finish() { out.resize(at); }
  template <class T>
  void put(const T& v) {
    raw(&v, sizeof(T));
  }
  void put(const Vec2& v) { put(v.x()), put(v.y()); }
  void all(std::span<const double> v) { raw(v.data(), v.size() * sizeof(double)); }
  void all(std::span<const Vec2> v) {
    static_assert(sizeof(Vec2) == 2 * sizeof(double));
    raw(v.data(), v.size() * sizeof(Vec2));
  }
};

struct Reader {
  std::span<const std::uint8_t> in;
  std::size_t at = 0;
  bool ok = true;
  template <class T>
  void get(T& v) {
    if (at + sizeof(T) > in.size()) {
      ok = false;
      return;
    }
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
  }
  void get(Vec2& v) {
    double x = 0, y = 0;
    get(x), get(y);
    v = Vec2(x, y);
  }
  template <class Vector>
  void all(Vector& v) {
    for (auto& x : v) get(x);
  }
};

// The records of many contacts are written per checkpoint: each is gathered into one small buffer
// and appended at once, not value by value through a bounds check each (with the health check's
// message built only on failure, bench step's integrate phase went 6.3–7.1 → 4.2–5.4 us a step).
// The bytes are those of the values put() one after the other.
template <class... T>
void put_packed(Writer& w, const T&... v) {
  std::uint8_t buf[(sizeof(T) + ...)];
  std::size_t at = 0;
  ((std::memcpy(buf + at, &v, sizeof(T)), at += sizeof(T)), ...);
  w.raw(buf, sizeof buf);
}

void put_memory(Writer& w, std::uint64_t key, const ContactMemory& m) {
  put_packed(w, key, m.xi_elastic, m.xi_total, static_cast<std::uint8_t>(m.sliding));
}

/// Reads a count and that many (key, memory) entries; false if the buffer ends first.
bool get_memories(Reader& r, std::vector<std::uint64_t>& keys, std::vector<ContactMemory>& mems) {
  std::uint64_t count = 0;
  r.get(count);
  if (!r.ok || count > r.in.size()) return false;
  for (std::uint64_t c = 0; c < count && r.ok; ++c) {
    std::uint64_t key = 0;
    ContactMemory m;
    std::uint8_t sliding = 0;
    r.get(key), r.get(m.xi_elastic), r.get(m.xi_total), r.get(sliding);
    m.sliding = sliding != 0;
    keys.push_back(key), mems.push_back(m);
  }
  return r.ok;
}

// Nothing to store. Unlike ContactMemory::is_zero (the contact loop's "already cleared"), a −0.0
// counts as zero here, as it always has in this format.
bool is_zero(const ContactMemory& m) {
  return m.xi_elastic == 0.0 && m.xi_total == 0.0 && !m.sliding;
}

// The last step's contact results, as for_each_contact reports them: they were evaluated at the
// predicted poses, which the corrected state does not hold, so they are saved rather than redone.
void put_out(Writer& w, std::uint64_t key, const PairOut& o) {
  put_packed(w, key, o.force.x(), o.force.y(), o.point.x(), o.point.y(), o.normal.x(), o.normal.y(),
             o.torque_i, o.torque_j, o.fn, o.ft, o.area);
}
void get_out(Reader& r, PairOut& o) {
  r.get(o.force), r.get(o.point), r.get(o.normal), r.get(o.torque_i), r.get(o.torque_j), r.get(o.fn),
      r.get(o.ft), r.get(o.area);
}
void put_out(Writer& w, std::uint64_t key, const WallOut& o) {
  put_packed(w, key, o.force.x(), o.force.y(), o.point.x(), o.point.y(), o.torque, o.fn, o.ft, o.area);
}
void get_out(Reader& r, WallOut& o) {
  r.get(o.force), r.get(o.point), r.get(o.torque), r.get(o.fn), r.get(o.ft), r.get(o.area);
}

}  // namespace

void seal_checkpoint(std::vector<std::uint8_t>& bytes) {
  const std::uint64_t sum = fnv1a(bytes.data(), bytes.size() - 8);
  std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
}

namespace {

// The state save() reads that changes from step to step, in one list: f(kept, live) for each
// field of a LastGood and its counterpart in the world.
// The sparse ones (LastGood::Sparse) are copied by keep_last_good and put back by put_back_sparse.
template <class Kept, class Live, class F>
void each_kept(Kept& k, Live& w, F&& f) {
  f(k.step, w.step), f(k.g, w.g), f(k.wall, w.wall), f(k.gravity, w.gravity);
  f(k.memory, w.memory), f(k.keys, w.nl.keys), f(k.pose, w.pose);
  f(k.wall_contact_force, w.wall_contact_force);
}

template <class Kept, class Live>
void put_back_sparse(const Kept& k, Live& w) {
  k.pair_out.put_back(w.pair_out), k.wall_out.put_back(w.wall_out), k.wall_memory.put_back(w.wall_memory);
}

}  // namespace

void World::Impl::keep_last_good() {
  keep_last_good_shared();
  keep_last_good_blocks();
}

void World::Impl::keep_last_good_blocks() {
  keep_last_good_parts(1);
  keep_last_good_block({0, n}, {0, static_cast<std::int64_t>(nl.keys.size())}, 0);
  keep_pending = false;
}

void World::Impl::keep_last_good_shared() {
  // each_kept's fields: the scalars here, the arrays sized here and filled by the blocks.
  last_good.step = step, last_good.wall = wall, last_good.gravity = gravity;
  last_good.wall_contact_force = wall_contact_force;
  auto size_like = [](auto& kept, const auto& live) { kept.resize(live.size()); };
  size_like(last_good.g.x, g.x), size_like(last_good.g.v, g.v), size_like(last_good.g.a, g.a);
  size_like(last_good.g.b, g.b), size_like(last_good.g.c, g.c), size_like(last_good.g.d, g.d);
  size_like(last_good.g.th, g.th), size_like(last_good.g.w, g.w), size_like(last_good.g.al, g.al);
  size_like(last_good.g.tb, g.tb), size_like(last_good.g.tc, g.tc), size_like(last_good.g.td, g.td);
  size_like(last_good.memory, memory), size_like(last_good.keys, nl.keys), size_like(last_good.pose, pose);
  keep_pending = true;
  last_good.taken = true;
}

void World::Impl::keep_last_good_parts(std::size_t parts) {
  last_good.pair_out.clear(pair_out.size(), parts);
  last_good.wall_out.clear(wall_out.size(), parts);
  last_good.wall_memory.clear(wall_memory.size(), parts);
}

void World::Impl::keep_last_good_block(Range grains, Range pairs, std::size_t part) {
  // Walked as the block is (walks_down).
  auto copy = [](auto& kept, const auto& live, Range r) {
    if (!live.empty()) copy_range(live, kept, r);
  };
  copy(last_good.g.x, g.x, grains), copy(last_good.g.v, g.v, grains), copy(last_good.g.a, g.a, grains);
  copy(last_good.g.b, g.b, grains), copy(last_good.g.c, g.c, grains), copy(last_good.g.d, g.d, grains);
  copy(last_good.g.th, g.th, grains), copy(last_good.g.w, g.w, grains), copy(last_good.g.al, g.al, grains);
  copy(last_good.g.tb, g.tb, grains), copy(last_good.g.tc, g.tc, grains), copy(last_good.g.td, g.td, grains);
  copy(last_good.pose, pose, grains);
  copy(last_good.memory, memory, pairs), copy(last_good.keys, nl.keys, pairs);
  // The contacts and memories save() writes: pairs with an area; the wall slots of the grains
  // touching a wall (wall_hit: a slot holds a contact or a memory only there).
  // (Kept by index: in either order.)
  each_index(pairs, [&](std::int64_t q) {
    const auto p = static_cast<std::size_t>(q);
    if (pair_out[p].area > 0.0) last_good.pair_out.keep(part, p, pair_out[p]);
  });
  each_index(grains, [&](std::int64_t grain) {
    const auto i = static_cast<std::size_t>(grain);
    if (wall_hit[i] == 0) return;
    for (int k = 0; k < kWallCount; ++k) {
      const auto q = i * kWallCount + static_cast<std::size_t>(k);
      if (wall_out[q].area > 0.0) last_good.wall_out.keep(part, q, wall_out[q]);
      if (!wall_memory.empty() && !is_zero(wall_memory[q]))
        last_good.wall_memory.keep(part, q, wall_memory[q]);
    }
  });
}

std::vector<std::uint8_t> World::Impl::sealed_last_good() const {
  if (!last_good.taken) return {};
  // A copy of the world with the kept state in place (on a failure, or when asked): save()
  // reads nothing else that changes from step to step.
  Impl s = *this;
  each_kept(last_good, s, [](const auto& kept, auto& live) { live = kept; });
  put_back_sparse(last_good, s);
  return s.save(true);
}

std::vector<std::uint8_t> World::Impl::save(bool seal) const {
  std::vector<std::uint8_t> bytes;
  // An upper bound of the size (per grain 176 bytes of state and pose, per memory 25, per pair
  // and wall contact 96 and 72, a few hundred fixed), trimmed at the end.
  Writer w{bytes};
  bytes.resize(1024 + static_cast<std::size_t>(n) * 360 + (memory.size() + wall_memory.size()) * 33 +
               pair_out.size() * 96 + wall_out.size() * 72);
  w.raw(kMagic, sizeof kMagic);
  const std::string version = RATCHET_VERSION;
  w.put(kFormat), w.put(static_cast<std::uint32_t>(version.size()));
  w.raw(version.data(), version.size());
  w.put(scene_digest);

  w.put(step), w.put(static_cast<std::uint32_t>(n)), w.put(static_cast<std::uint8_t>(gear));
  w.all(g.x), w.all(g.v), w.all(g.a), w.all(g.th), w.all(g.w), w.all(g.al);
  if (gear) w.all(g.b), w.all(g.c), w.all(g.d), w.all(g.tb), w.all(g.tc), w.all(g.td);
  for (const WallDof& d : wall)
    w.put(d.x), w.put(d.v), w.put(d.a), w.put(d.b), w.put(d.c), w.put(d.d), w.put(d.stress);
  w.put(static_cast<std::uint8_t>(gravity.has_value()));
  w.put(gravity ? gravity->x() : 0.0), w.put(gravity ? gravity->y() : 0.0);

  std::uint64_t count = 0;
  for (const ContactMemory& m : memory) count += !is_zero(m);
  w.put(count);
  for (std::size_t p = 0; p < memory.size(); ++p)
    if (!is_zero(memory[p])) put_memory(w, nl.keys[p], memory[p]);
  count = 0;
  for (const ContactMemory& m : wall_memory) count += !is_zero(m);
  w.put(count);
  for (std::size_t s = 0; s < wall_memory.size(); ++s)
    if (!is_zero(wall_memory[s])) put_memory(w, s, wall_memory[s]);

  // The last step's reported contacts and the predicted poses they were evaluated at.
  for (const Pose& p : pose) put_packed(w, p.r.x(), p.r.y(), p.q.c, p.q.s);
  count = 0;
  for (const PairOut& o : pair_out) count += o.area > 0.0;
  w.put(count);
  for (std::size_t p = 0; p < pair_out.size(); ++p)
    if (pair_out[p].area > 0.0) put_out(w, nl.keys[p], pair_out[p]);
  count = 0;
  for (const WallOut& o : wall_out) count += o.area > 0.0;
  w.put(count);
  for (std::size_t q = 0; q < wall_out.size(); ++q)
    if (wall_out[q].area > 0.0) put_out(w, static_cast<std::uint64_t>(q), wall_out[q]);
  for (const double f : wall_contact_force) w.put(f);

  w.put(std::uint64_t{0});
  w.finish();
  if (seal) seal_checkpoint(w.out);
  return bytes;
}

Result<bool> World::Impl::restore(std::span<const std::uint8_t> bytes) {
  using R = Result<bool>;
  if (bytes.size() < 8 + 8 + 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    return R::failure("not a Ratchet checkpoint");
  std::uint64_t stored_sum = 0;
  std::memcpy(&stored_sum, bytes.data() + bytes.size() - 8, 8);
  Reader r{bytes.first(bytes.size() - 8), 8};
  std::uint32_t format = 0, vlen = 0;
  r.get(format), r.get(vlen);
  if (format != kFormat)
    return R::failure("checkpoint format " + std::to_string(format) + ", this ratchet reads format " +
                      std::to_string(kFormat));
  if (!r.ok || r.at + vlen > r.in.size()) return R::failure("checkpoint is truncated");
  // The checksum before the version: a damaged version field is damage, not another version.
  if (fnv1a(bytes.data(), bytes.size() - 8) != stored_sum)
    return R::failure("checkpoint is truncated or corrupt (checksum)");
  const std::string version(reinterpret_cast<const char*>(r.in.data() + r.at), vlen);
  r.at += vlen;
  if (version != RATCHET_VERSION) {
    const bool printable = vlen <= 32 && std::all_of(version.begin(), version.end(),
                                                     [](char c) { return c >= 0x21 && c <= 0x7e; });
    return R::failure("checkpoint written by ratchet " + (printable ? version : std::string("(unreadable)")) +
                      ", this is ratchet " + RATCHET_VERSION +
                      " (trajectories are only bitwise reproducible within one version)");
  }
  std::uint64_t hash = 0;
  r.get(hash);
  if (hash != scene_digest)
    return R::failure("checkpoint was written from another scene (scene hash differs)");

  Impl s = *this;  // restore into a copy, commit only if everything reads
  std::uint32_t count_n = 0;
  std::uint8_t is_gear = 0;
  r.get(s.step), r.get(count_n), r.get(is_gear);
  if (!r.ok || count_n != static_cast<std::uint32_t>(n) || (is_gear != 0) != gear)
    return R::failure("checkpoint does not match the scene (grain count or integrator)");
  r.all(s.g.x), r.all(s.g.v), r.all(s.g.a), r.all(s.g.th), r.all(s.g.w), r.all(s.g.al);
  if (gear) r.all(s.g.b), r.all(s.g.c), r.all(s.g.d), r.all(s.g.tb), r.all(s.g.tc), r.all(s.g.td);
  for (WallDof& d : s.wall)
    r.get(d.x), r.get(d.v), r.get(d.a), r.get(d.b), r.get(d.c), r.get(d.d), r.get(d.stress);
  std::uint8_t has_gravity = 0;
  double gx = 0.0, gy = 0.0;
  r.get(has_gravity), r.get(gx), r.get(gy);
  s.gravity = has_gravity ? std::optional<Vec2>(Vec2(gx, gy)) : std::nullopt;

  // Two keyed lists: grain–grain memory by pair key, grain–wall memory by slot.
  std::vector<std::uint64_t> keys, slots;
  std::vector<ContactMemory> mems, wall_mems;
  if (!get_memories(r, keys, mems) || !get_memories(r, slots, wall_mems))
    return R::failure("checkpoint is truncated");
  for (std::size_t c = 0; c < slots.size(); ++c) {
    if (slots[c] >= s.wall_memory.size())
      return R::failure("checkpoint holds wall memory this scene has no room for");
    s.wall_memory[slots[c]] = wall_mems[c];
  }
  if ((!keys.empty() && !friction))
    return R::failure("checkpoint holds tangential memory but the scene has no friction");

  // Rebuild the neighbour list at the restored positions and put the memory back by key.
  for (int i = 0; i < n; ++i)
    s.pose[i] = Pose::from(s.g.x[i], s.g.th[i]), s.vel[i] = s.g.v[i], s.omega[i] = s.g.w[i];
  s.update_planes();
  s.nl.keys.clear();
  s.memory.clear();
  s.rebuild_neighbours();
  const auto slot_of = [&s](std::uint64_t key) -> std::int64_t {
    const auto it = std::lower_bound(s.nl.keys.begin(), s.nl.keys.end(), key);
    return it != s.nl.keys.end() && *it == key ? it - s.nl.keys.begin() : -1;
  };
  if (friction) {
    for (std::size_t c = 0; c < keys.size(); ++c) {
      const std::int64_t p = slot_of(keys[c]);
      if (p < 0) return R::failure("checkpoint holds memory of a pair that cannot be in contact (corrupt)");
      s.memory[static_cast<std::size_t>(p)] = mems[c];
    }
  }
  // The last step's reported contacts, at the predicted poses.
  for (Pose& p : s.pose) r.get(p.r), r.get(p.q.c), r.get(p.q.s);
  std::fill(s.pair_out.begin(), s.pair_out.end(), PairOut{});
  std::fill(s.wall_out.begin(), s.wall_out.end(), WallOut{});
  std::uint64_t count = 0;
  r.get(count);
  if (!r.ok || count > r.in.size()) return R::failure("checkpoint is truncated");
  s.active_pairs = static_cast<std::int64_t>(count);
  for (std::uint64_t c = 0; c < count && r.ok; ++c) {
    std::uint64_t key = 0;
    PairOut o;
    r.get(key), get_out(r, o);
    const std::int64_t p = slot_of(key);
    if (!r.ok || p < 0) return R::failure("checkpoint holds a contact of a pair that cannot touch (corrupt)");
    s.pair_out[static_cast<std::size_t>(p)] = o;
  }
  r.get(count);
  if (!r.ok || count > r.in.size()) return R::failure("checkpoint is truncated");
  for (std::uint64_t c = 0; c < count && r.ok; ++c) {
    std::uint64_t q = 0;
    WallOut o;
    r.get(q), get_out(r, o);
    if (!r.ok || q >= s.wall_out.size())
      return R::failure("checkpoint holds a wall contact out of range (corrupt)");
    s.wall_out[q] = o;
  }
  for (double& f : s.wall_contact_force) r.get(f);
  if (!r.ok || r.at != r.in.size()) return R::failure("checkpoint is truncated or has trailing data");
  // wall_hit from the restored slots (a contact or a memory), as the wall loop leaves it: the
  // last-good copy below reads the slots of those grains only.
  for (std::size_t q = 0; q < s.wall_out.size(); ++q) {
    const bool held = s.wall_out[q].area > 0.0 || (!s.wall_memory.empty() && !is_zero(s.wall_memory[q]));
    auto& hit = s.wall_hit[q / kWallCount];
    if (q % kWallCount == 0) hit = 0;
    if (held) hit = static_cast<std::uint8_t>(hit | 1u << (q % kWallCount));
  }
  s.profile = profile;
  s.failure.reset();
  *this = std::move(s);
  keep_last_good();  // save() of the restored state writes `bytes` again (tested)
  return true;
}

std::uint64_t World::Impl::hash() const {
  const std::vector<std::uint8_t> bytes = save();
  return fnv1a(bytes.data(), bytes.size());
}

}  // namespace ratchet
