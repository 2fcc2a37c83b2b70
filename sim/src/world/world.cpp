// World: construction from a SceneDef (only the effects it names), the step, state accessors.
#include "ratchet/sim/world/world.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <thread>
#include <tuple>
#if defined(__linux__)
#include <sched.h>
#endif

#include "geometry/overlap_internal.h"
#include "ratchet/sim/integrate/gear5.h"
#include "world/world_impl.h"

namespace ratchet {

namespace {
template <class T>
void resize_all(std::size_t n, detail::LineVector<T>& a, detail::LineVector<T>& b, detail::LineVector<T>& c,
                const T& zero) {
  a.assign(n, zero), b.assign(n, zero), c.assign(n, zero);
}
}  // namespace

Result<World> World::create(const SceneDef& scene) {
  if (std::string why = validate(scene); !why.empty()) return Result<World>::failure(why);
  auto w = std::make_unique<Impl>();
  w->scene = scene;
  w->scene_digest = scene_hash(scene);
  w->gravity = scene.gravity;
  const int n = static_cast<int>(scene.grains.size());
  w->n = n;
  const auto un = static_cast<std::size_t>(n);
  for (const GrainDef& gd : scene.grains) {
    w->area.push_back(gd.shape.area());
    w->mass.push_back(scene.density * gd.shape.area());
    w->inv_mass.push_back(1.0 / w->mass.back());
    w->inertia.push_back(gd.shape.inertia(scene.density));
    w->inv_inertia.push_back(1.0 / w->inertia.back());
    w->radius.push_back(gd.shape.bounding_radius());
    w->req.push_back(gd.shape.equivalent_radius());
  }

  // Effects, decided once. A viscosity of exactly 0 is no viscosity at all.
  w->gear = scene.integrator == IntegratorKind::kGear5;
  w->friction = scene.friction.has_value();
  w->wall_friction = has_wall_friction(scene);
  w->viscous = scene.viscosity.has_value() && scene.viscosity->nu > 0.0;
  w->nu = w->viscous ? scene.viscosity->nu : 0.0;
  w->params = {scene.kn, w->friction ? scene.friction->kt : 1.0, w->friction ? scene.friction->mu : 0.0,
               w->nu};
  for (int k = 0; k < kWallCount; ++k) {
    w->has_wall[k] = scene.walls[k].has_value();
    if (!w->has_wall[k]) continue;
    const WallDef& d = *scene.walls[k];
    w->wall_params[k] = {scene.kn, w->friction ? scene.friction->kt : 1.0, d.friction, w->nu};
    w->wall[k].x = d.position;
    w->wall[k].v = d.mode == WallMode::kVelocity ? d.velocity : 0.0;  // stress walls start at rest
    w->wall[k].stress = d.mode == WallMode::kStress ? d.stress : 0.0;
  }
  choose_kernels(*w);
  w->small_pairs_avx2 = overlap_detail::small_pairs_take_avx2();
  // RATCHET_APART=off: every candidate pair goes to the clipper at every step (to compare; the
  // results are the same). Anything but "off" or "auto" is a typo, said so, not silently obeyed.
  if (const char* env = std::getenv("RATCHET_APART"); env != nullptr && *env != '\0') {
    if (std::strcmp(env, "off") == 0)
      w->apart_cache = false;
    else if (static std::atomic<bool> said{false}; std::strcmp(env, "auto") != 0 && !said.exchange(true))
      std::fprintf(stderr, "ratchet: RATCHET_APART=%s is neither \"off\" nor \"auto\"; using auto\n", env);
  }

  // State.
  GrainState& g = w->g;
  for (const GrainDef& gd : scene.grains) {
    g.x.push_back(gd.position), g.v.push_back(gd.velocity), g.th.push_back(gd.angle), g.w.push_back(gd.omega);
  }
  g.a.assign(un, Vec2::Zero()), g.al.assign(un, 0.0);
  if (w->gear) resize_all(un, g.b, g.c, g.d, Vec2(Vec2::Zero())), resize_all(un, g.tb, g.tc, g.td, 0.0);
  w->pose.resize(un), w->vel = g.v, w->omega = g.w;
  for (int i = 0; i < n; ++i) w->pose[i] = Pose::from(g.x[i], g.th[i]);
  w->acc_new.assign(un, Vec2::Zero()), w->alpha_new.assign(un, 0.0);
  w->ke_term.assign(un, 0.0);
  w->wall_out.assign(un * kWallCount, WallOut{});
  w->wall_hit.assign(un, 0);
  if (w->wall_friction) w->wall_memory.assign(un * kWallCount, ContactMemory{});
  w->nl.skin = scene.skin;
  w->update_planes();
  w->rebuild_neighbours();

  // Initial accelerations from the initial state (a zero-length memory step: nothing advances).
  w->evaluate_forces(0.0);
  g.a = w->acc_new, g.al = w->alpha_new;
  for (int k = 0; k < kWallCount; ++k)
    if (w->is_stress_wall(k)) w->wall[k].a = w->wall_acc_new[k];
  if (w->gear) w->gear_startup();
  w->profile = StepProfile{};
  if (!w->check_health()) return Result<World>::failure("initial state: " + w->failure->message);
  return World(std::move(w));
}

void World::Impl::gear_startup() {
  // Gear-5 needs the third to fifth derivatives at t = 0; starting them at zero costs the method
  // its order (measured: global order 2 instead of 5 with viscous forces). They are estimated by
  // finite differences of the acceleration at t = h, 2h, 3h along the Taylor path of the current
  // estimates, twice (the second pass uses the first pass's derivatives for the path). Contact
  // memory advances along the path and is put back afterwards: nothing of the state changes
  // except b, c, d.
  const double h = scene.dt;
  const GrainState start = g;
  const auto wall_start = wall;
  const auto memory_start = memory, wall_memory_start = wall_memory;
  std::array<detail::LineVector<Vec2>, 4> acc;
  std::array<detail::LineVector<double>, 4> alpha;
  std::array<std::array<double, kWallCount>, 4> wacc{};
  acc[0] = start.a, alpha[0] = start.al;
  for (int k = 0; k < kWallCount; ++k) wacc[0][k] = wall_start[k].a;
  auto taylor = [](auto x, auto v, auto a, auto b, auto c, auto d, double t) {
    gear5::predict(x, v, a, b, c, d, t);
    return std::pair{x, v};
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (int s = 1; s <= 3; ++s) {
      const double t = s * h;
      for (int i = 0; i < n; ++i) {
        std::tie(g.x[i], g.v[i]) = taylor(start.x[i], start.v[i], start.a[i], g.b[i], g.c[i], g.d[i], t);
        std::tie(g.th[i], g.w[i]) =
            taylor(start.th[i], start.w[i], start.al[i], g.tb[i], g.tc[i], g.td[i], t);
        pose[i] = Pose::from(g.x[i], g.th[i]), vel[i] = g.v[i], omega[i] = g.w[i];
      }
      for (int k = 0; k < kWallCount; ++k) {
        if (!has_wall[k]) continue;
        const WallDof& d0 = wall_start[k];
        if (scene.walls[k]->mode == WallMode::kStress)
          std::tie(wall[k].x, wall[k].v) = taylor(d0.x, d0.v, d0.a, wall[k].b, wall[k].c, wall[k].d, t);
        else if (scene.walls[k]->mode == WallMode::kVelocity)
          wall[k].x = d0.x + d0.v * t;
      }
      update_planes();
      evaluate_forces(h);  // memory advances by h per point along the path
      acc[s] = acc_new, alpha[s] = alpha_new;
      for (int k = 0; k < kWallCount; ++k) wacc[s][k] = wall_acc_new[k];
    }
    // One-sided differences of a at 0, h, 2h, 3h (exact for a cubic in t).
    auto fit = [h](const auto& a0, const auto& a1, const auto& a2, const auto& a3, auto& b, auto& c,
                   auto& d) {
      b = (-11.0 * a0 + 18.0 * a1 - 9.0 * a2 + 2.0 * a3) / (6.0 * h);
      c = (2.0 * a0 - 5.0 * a1 + 4.0 * a2 - a3) / (h * h);
      d = (-a0 + 3.0 * a1 - 3.0 * a2 + a3) / (h * h * h);
    };
    for (int i = 0; i < n; ++i) {
      fit(acc[0][i], acc[1][i], acc[2][i], acc[3][i], g.b[i], g.c[i], g.d[i]);
      fit(alpha[0][i], alpha[1][i], alpha[2][i], alpha[3][i], g.tb[i], g.tc[i], g.td[i]);
    }
    for (int k = 0; k < kWallCount; ++k)
      if (is_stress_wall(k))
        fit(wacc[0][k], wacc[1][k], wacc[2][k], wacc[3][k], wall[k].b, wall[k].c, wall[k].d);
    memory = memory_start, wall_memory = wall_memory_start;
    forget_apart();  // the memory went back: a pair skipped as apart might hold some again
  }
  // Back to t = 0 with the new derivatives, and the contact views of the initial state.
  const GrainState fitted = g;
  g = start;
  g.b = fitted.b, g.c = fitted.c, g.d = fitted.d, g.tb = fitted.tb, g.tc = fitted.tc, g.td = fitted.td;
  for (int k = 0; k < kWallCount; ++k) {
    const WallDof fitted_wall = wall[k];
    wall[k] = wall_start[k];
    wall[k].b = fitted_wall.b, wall[k].c = fitted_wall.c, wall[k].d = fitted_wall.d;
  }
  for (int i = 0; i < n; ++i) pose[i] = Pose::from(g.x[i], g.th[i]), vel[i] = g.v[i], omega[i] = g.w[i];
  update_planes();
  evaluate_forces(0.0);
  memory = memory_start, wall_memory = wall_memory_start;
  forget_apart();
}

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::World(const World& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
World::~World() = default;

bool World::step() {
  Impl& w = *impl_;
  if (w.failure) return false;
  w.step_begin();
  // The grains' prediction, the neighbour list, the forces and the grains' correction, each
  // thread on its own grains (it times every phase itself).
  w.evaluate_forces(w.scene.dt, true);
  return w.step_end();
}

void World::Impl::step_begin() {
  const auto t0 = Clock::now();
  predict_walls();
  profile.predict += seconds_since(t0);
}

bool World::Impl::step_end() {
  const auto t0 = Clock::now();
  correct_walls();
  ++step;
  ++profile.steps;
  const bool healthy = check_health();
  profile.integrate += seconds_since(t0);
  if (!healthy) {
    Failure f = *failure;
    restore(sealed_last_good());  // back to the last state that passed a check
    failure = std::move(f);
    return false;
  }
  return true;
}

bool World::advance(std::int64_t steps) {
  return advance(steps, nullptr);
}

bool World::advance(std::int64_t steps, const std::function<bool()>& after_each) {
  if (impl_->threads > 1 && steps > 1) return impl_->advance_team(steps, after_each);
  for (std::int64_t s = 0; s < steps; ++s) {
    if (!step()) return false;
    if (after_each && !after_each()) break;
  }
  return true;
}

void World::record_ended_contacts(bool on) {
  impl_->record_ended = on;
  if (!on) impl_->ended.clear();
}

std::vector<std::uint64_t> World::take_ended_contacts() {
  std::vector<std::uint64_t> keys;
  keys.swap(impl_->ended);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

const std::optional<Failure>& World::failure() const {
  return impl_->failure;
}

TimeStepAdvice World::time_step_advice() const {
  return impl_->dt_advice();
}
int World::usable_cpus() {
  static const int count = [] {
#if defined(__linux__)
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof(set), &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
#endif
    const unsigned n = std::thread::hardware_concurrency();
    return n > 0 ? static_cast<int>(n) : 1;
  }();
  return count;
}

void World::set_threads(int threads) {
  impl_->threads = std::max(1, threads);
}
int World::threads() const {
  return impl_->threads;
}

const SceneDef& World::scene() const {
  return impl_->scene;
}
int World::grain_count() const {
  return impl_->n;
}
std::int64_t World::step_count() const {
  return impl_->step;
}
double World::time() const {
  return static_cast<double>(impl_->step) * impl_->scene.dt;
}
const ConvexPolygon& World::shape(int i) const {
  return impl_->shape_of(static_cast<std::uint32_t>(i));
}
double World::mass(int i) const {
  return impl_->mass[i];
}
double World::inertia(int i) const {
  return impl_->inertia[i];
}
Vec2 World::position(int i) const {
  return impl_->g.x[i];
}
double World::angle(int i) const {
  return impl_->g.th[i];
}
Vec2 World::velocity(int i) const {
  return impl_->g.v[i];
}
double World::omega(int i) const {
  return impl_->g.w[i];
}
bool World::has_wall(WallSide side) const {
  return impl_->has_wall[static_cast<int>(side)];
}

WallView World::wall(WallSide side) const {
  const int k = static_cast<int>(side);
  WallView v;
  v.side = side;
  if (!impl_->has_wall[k]) return v;
  v.mode = impl_->scene.walls[k]->mode;
  v.position = impl_->wall[k].x;
  v.velocity = impl_->wall[k].v;
  v.stress = impl_->wall[k].stress;
  v.contact_force = impl_->wall_contact_force[k];
  return v;
}

void World::set_wall_stress(WallSide side, double stress) {
  impl_->wall[static_cast<int>(side)].stress = stress;
}
void World::set_gravity(std::optional<Vec2> gravity) {
  impl_->gravity = gravity;
}
const std::optional<Vec2>& World::gravity() const {
  return impl_->gravity;
}

double World::kinetic_energy() const {
  const Impl& w = *impl_;
  double ke = 0.0;
  for (int i = 0; i < w.n; ++i)
    ke += 0.5 * (w.mass[i] * w.g.v[i].squaredNorm() + w.inertia[i] * w.g.w[i] * w.g.w[i]);
  for (int k = 0; k < kWallCount; ++k)
    if (w.is_stress_wall(k)) ke += 0.5 * w.scene.walls[k]->mass * w.wall[k].v * w.wall[k].v;
  return ke;
}

double World::potential_energy_gravity() const {
  const Impl& w = *impl_;
  if (!w.gravity) return 0.0;
  double u = 0.0;
  for (int i = 0; i < w.n; ++i) u -= w.mass[i] * w.gravity->dot(w.g.x[i]);
  return u;
}

double World::wall_elastic_energy() const {
  // U = (k_n / L_c) ∫_0^δ A(s) ds for each grain–wall contact, δ the penetration. A(s) is
  // piecewise quadratic in s between the depths of the vertices, so Simpson's rule on each piece
  // is exact.
  const Impl& w = *impl_;
  double energy = 0.0;
  for (int i = 0; i < w.n; ++i) {
    const Pose pose = Pose::from(w.g.x[i], w.g.th[i]);
    const ConvexPolygon& shape = w.shape_of(static_cast<std::uint32_t>(i));
    for (int k = 0; k < kWallCount; ++k) {
      if (!w.has_wall[k]) continue;
      const HalfPlane& p = w.plane[k];
      std::vector<double> depth{0.0};
      double delta = 0.0;
      for (const Vec2& v : shape.vertices())
        delta = std::max(delta, p.offset - p.normal.dot(pose.to_world(v)));
      if (delta <= 0.0) continue;
      for (const Vec2& v : shape.vertices()) {
        const double s =
            delta - (p.offset - p.normal.dot(pose.to_world(v)));  // wall depth at which v is reached
        if (s > 0.0 && s < delta) depth.push_back(s);
      }
      depth.push_back(delta);
      std::sort(depth.begin(), depth.end());
      auto area_at = [&](double s) {
        return overlap(shape, pose, HalfPlane{p.normal, p.offset - (delta - s)}).area;
      };
      double integral = 0.0;
      for (std::size_t q = 0; q + 1 < depth.size(); ++q) {
        const double s0 = depth[q], s1 = depth[q + 1];
        integral += (s1 - s0) / 6.0 * (area_at(s0) + 4.0 * area_at(0.5 * (s0 + s1)) + area_at(s1));
      }
      energy += w.scene.kn / characteristic_length_wall(w.req[i]) * integral;
    }
  }
  return energy;
}

void World::for_each_contact(const std::function<void(const ContactView&)>& f) const {
  const Impl& w = *impl_;
  for (std::size_t p = 0; p < w.pair_out.size(); ++p) {
    const PairOut& po = w.pair_out[p];
    if (!(po.area > 0.0)) continue;
    ContactView c;
    c.i = static_cast<int>(detail::key_first(w.nl.keys[p]));
    c.j = static_cast<int>(detail::key_second(w.nl.keys[p]));
    c.point = w.pose[c.i].r + po.point;
    c.normal = po.normal;
    c.area = po.area, c.fn = po.fn, c.ft = po.ft, c.force = po.force;
    if (w.friction) {
      c.xi_elastic = w.memory[p].xi_elastic, c.xi_total = w.memory[p].xi_total,
      c.sliding = w.memory[p].sliding;
    }
    f(c);
  }
  for (int i = 0; i < w.n; ++i) {
    for (int k = 0; k < kWallCount; ++k) {
      const std::size_t slot = static_cast<std::size_t>(i) * kWallCount + k;
      const WallOut& wo = w.wall_out[slot];
      if (!(wo.area > 0.0)) continue;
      ContactView c;
      c.i = i, c.j = -1 - k, c.wall = k;
      c.point = w.pose[i].r + wo.point;
      c.normal = w.plane[k].normal;
      c.area = wo.area, c.fn = wo.fn, c.ft = wo.ft, c.force = wo.force;
      if (w.wall_friction) {
        const ContactMemory& m = w.wall_memory[slot];
        c.xi_elastic = m.xi_elastic, c.xi_total = m.xi_total, c.sliding = m.sliding;
      }
      f(c);
    }
  }
}

int World::contact_count() const {
  return static_cast<int>(impl_->active_pairs);
}
bool World::has_tangential_memory() const {
  return impl_->friction || impl_->wall_friction;
}
std::size_t World::tangential_memory_size() const {
  return impl_->memory.size() + impl_->wall_memory.size();
}
std::uint64_t World::state_hash() const {
  return impl_->hash();
}
const StepProfile& World::profile() const {
  return impl_->profile;
}
void World::reset_profile() {
  impl_->profile = StepProfile{};
}

std::vector<std::uint8_t> World::save_state() const {
  return impl_->save();
}
std::vector<std::uint8_t> World::save_last_good_state() const {
  // Between two steps of advance()'s team (from its after_each) a passed check's copy may be
  // pending, for the threads to take at the next step: taken here instead (the same bytes).
  if (impl_->keep_pending) impl_->keep_last_good_blocks();
  return impl_->sealed_last_good();
}
Result<bool> World::restore_state(std::span<const std::uint8_t> bytes) {
  Result<bool> r = impl_->restore(bytes);
  if (r) impl_->failure.reset();
  return r;
}

}  // namespace ratchet
