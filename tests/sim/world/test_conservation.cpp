// Conservation laws the engine must keep: momentum and angular momentum in free collisions (the
// pair forces are equal and opposite at the same point), and energy against a straight wall (the
// only place where the overlap-area law is conservative, MODEL.md).
#include <catch2/catch.hpp>
#include <cmath>

#include "ratchet/sim/core/random.h"
#include "ratchet/sim/world/world.h"
#include "support/fpe.h"
#include "support/scenes.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {

struct Momenta {
  Vec2 p = Vec2::Zero();
  double l = 0.0;  // about the origin
};
Momenta momenta(const World& w) {
  Momenta m;
  for (int i = 0; i < w.grain_count(); ++i) {
    m.p += w.mass(i) * w.velocity(i);
    m.l += w.mass(i) * cross(w.position(i), w.velocity(i)) + w.inertia(i) * w.omega(i);
  }
  return m;
}

/// Six Voronoi grains thrown at each other, turning, with friction and viscosity: many oblique,
/// multi-contact collisions and no external force.
SceneDef free_collisions(IntegratorKind integrator) {
  VoronoiDef vd;
  vd.nx = 3, vd.ny = 2, vd.seed = 5;
  const VoronoiSample sample = make_voronoi_sample(vd).value();
  SceneDef s;
  Rng rng(11);
  const Vec2 centre(1.5, 1.0);
  for (std::size_t i = 0; i < sample.grains.size(); ++i) {
    const Vec2 r = centre + 1.15 * (sample.centroids[i] - centre);
    const Vec2 v = -0.02 * (r - centre) + Vec2(rng.uniform(-0.005, 0.005), rng.uniform(-0.005, 0.005));
    s.grains.push_back(grain(sample.grains[i], r, v, rng.uniform(-0.2, 0.2), rng.uniform(-0.01, 0.01)));
  }
  s.friction = FrictionDef{};
  s.viscosity = ViscosityDef{0.1};
  s.integrator = integrator;
  s.dt = 0.02;
  return s;
}

}  // namespace

TEST_CASE("conservation: momentum and angular momentum in free collisions, to round-off",
          "[world][conservation]") {
  for (IntegratorKind integrator : {IntegratorKind::kVerlet, IntegratorKind::kGear5}) {
    INFO((integrator == IntegratorKind::kVerlet ? "verlet" : "gear5"));
    World w = World::create(free_collisions(integrator)).value();
    const Momenta m0 = momenta(w);
    double scale_p = 0.0, scale_l = 0.0;  // Σ|m v| and Σ|L_i|: what round-off is relative to
    for (int i = 0; i < w.grain_count(); ++i) {
      scale_p += w.mass(i) * w.velocity(i).norm();
      scale_l +=
          std::abs(w.mass(i) * cross(w.position(i), w.velocity(i))) + std::abs(w.inertia(i) * w.omega(i));
    }
    int max_contacts = 0;
    for (int k = 0; k < 400; ++k) {
      REQUIRE(trapped([&] { return w.advance(10); }));
      max_contacts = std::max(max_contacts, w.contact_count());
    }
    REQUIRE(max_contacts >= 3);  // the grains did collide
    const Momenta m1 = momenta(w);
    // 4000 steps: each adds a few ulps of Σ|m v| (the forces are exactly opposite; a = F/m rounds).
    CHECK((m1.p - m0.p).norm() < 1e-12 * scale_p);
    // Verlet keeps Σ r × m v + I ω exactly in exact arithmetic (the net torque about any point is
    // zero at the step's positions); Gear-5's corrector moves x and v by different multiples of one
    // correction, which conserves it only to the integrator's truncation error (O(dt⁵) per step here).
    if (integrator == IntegratorKind::kVerlet)
      CHECK(std::abs(m1.l - m0.l) < 1e-12 * scale_l);
    else
      CHECK(std::abs(m1.l - m0.l) < 1e-6 * scale_l);
  }
}

TEST_CASE("conservation: frictionless undamped bounces on a wall keep energy within 1e-6 (Verlet, 1e6 steps)",
          "[world][conservation]") {
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 1.0)));
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  s.gravity = Vec2(0.0, -1e-3);
  s.integrator = IntegratorKind::kVerlet;
  s.dt = 0.002;
  World w = World::create(s).value();
  auto energy = [&] { return w.kinetic_energy() + w.potential_energy_gravity() + w.wall_elastic_energy(); };
  const double e0 = energy();
  // Energy relative to the lowest point (the equilibrium overlap is negligible): mgh with h = 0.5.
  const double scale = 1.0 * 1e-3 * 0.5;
  double worst = 0.0;
  int bounces = 0;
  bool in_contact = false;
  for (int k = 0; k < 1000; ++k) {
    REQUIRE(w.advance(1000));
    worst = std::max(worst, std::abs(energy() - e0));
    const bool c = w.position(0).y() < 0.5;
    bounces += c && !in_contact;
    in_contact = c;
  }
  INFO("bounces seen (sampled) " << bounces);
  CHECK(w.step_count() == 1000000);
  // It bounced: without the floor the energy would be conserved as well, by free flight. A fall of
  // 0.5 at g = 1e-3 and back takes 2 sqrt(2 · 0.5 / 1e-3) ≈ 63 t_s: about 31 bounces in 2000 t_s;
  // samples 2 t_s apart see the centroid below its resting height in 19 of them.
  CHECK(bounces >= 15);
  // Symplectic: the error stays bounded (O((ω dt)²) ≈ 2e-6 of the contact energy, a tiny part of
  // mgh), it does not drift.
  CHECK(worst < 1e-6 * scale);
}
