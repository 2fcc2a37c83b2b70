// MODEL.md's analytic cases 1–6, each against its closed form with the tolerance stated and why.
#include <catch2/catch.hpp>
#include <cmath>

#include "ratchet/sim/world/world.h"
#include "support/fpe.h"
#include "support/scenes.h"
#include "support/world.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {

void run(World& w, double duration) {
  const auto steps = static_cast<std::int64_t>(std::llround(duration / w.scene().dt));
  const bool ok = trapped([&] { return w.advance(steps); });
  INFO((w.failure() ? w.failure()->message : std::string()));
  REQUIRE(ok);
}

struct WallContact {
  double area = 0.0, xi_elastic = 0.0;
  Vec2 point = Vec2::Zero();
  int count = 0;
};
WallContact wall_contact(const World& w, int grain) {
  WallContact c;
  w.for_each_contact([&](const ContactView& v) {
    if (v.wall >= 0 && v.i == grain)
      c.area += v.area, c.point = v.point, c.xi_elastic = v.xi_elastic, ++c.count;
  });
  return c;
}

const double kR = std::sqrt(1.0 / M_PI);  // equivalent radius of a unit square

}  // namespace

TEST_CASE("analytic 1: a grain at rest on a wall has overlap m g L_c / k_n below its centroid",
          "[world][analytic]") {
  for (IntegratorKind integrator : {IntegratorKind::kGear5, IntegratorKind::kVerlet}) {
    SceneDef s;
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.3, 0.5)));
    wall(s, WallSide::kBottom) = fixed_wall(0.0);
    const double g = 1e-3;
    s.gravity = Vec2(0.0, -g);
    s.viscosity = ViscosityDef{0.5};
    s.integrator = integrator;
    s.dt = 0.05;
    World w = make_world(s);
    run(w, 300.0);  // the oscillation decays as exp(−ν t / 2) = e^−75: far below round-off
    const WallContact c = wall_contact(w, 0);
    REQUIRE(c.count == 1);
    // Exact balance k_n A / L_c = m g at rest, L_c = 4 R: only round-off remains.
    CHECK(c.area == Approx(1.0 * g * 4.0 * kR / 1.0).epsilon(1e-9));
    CHECK(std::abs(c.point.x() - w.position(0).x()) < 1e-12);
    CHECK(std::abs(w.angle(0)) < 1e-12);
  }
}

TEST_CASE("analytic 2: the k-th overlap from the top of a column is k m g L_c / k_n", "[world][analytic]") {
  const int n = 5;
  SceneDef s;
  for (int k = 0; k < n; ++k) s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5 + k)));
  // With friction: a frictionless stack of squares buckles in this model (the chord normal follows
  // the tilt of one face, a follower force), from round-off at 1e-17 to visible in 150 t_s.
  wall(s, WallSide::kBottom) = fixed_wall(0.0, 0.5);
  s.friction = FrictionDef{0.5, 0.33};
  const double g = 1e-3;
  s.gravity = Vec2(0.0, -g);
  s.viscosity = ViscosityDef{0.5};
  s.dt = 0.02;
  World w = make_world(s);
  run(w, 2500.0);                        // the slowest (rocking) mode needs ~2000 t_s to fall below 1e-9
  std::vector<double> area(n + 1, 0.0);  // area[k]: contact below the k-th grain from the top
  w.for_each_contact([&](const ContactView& v) {
    const int upper = v.wall >= 0 ? v.i : std::max(v.i, v.j);  // grain 0 is at the bottom
    area[n - upper] += v.area;
  });
  for (int k = 1; k < n; ++k) {
    INFO("contact " << k << " from the top");
    CHECK(area[k] == Approx(k * g * (2.0 * kR)).epsilon(1e-8));  // grain–grain: L_c = 4R²/2R = 2R
  }
  CHECK(area[n] == Approx(n * g * (4.0 * kR)).epsilon(1e-8));  // the wall: L_c = 4R
}

TEST_CASE("analytic 3: face-on impact of two squares, contact time and restitution", "[world][analytic]") {
  // k_eff = k_n w / L_c, ω0 = sqrt(k_eff / m*), ζ = ν / (2 ω0).
  const double nu = 0.05, v0 = 0.01, dt = 0.002;
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(-0.5 - 2 * v0 * dt, 0.0), Vec2(v0, 0.0)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.5 + 2 * v0 * dt, 0.0), Vec2(-v0, 0.0)));
  s.viscosity = ViscosityDef{nu};
  s.dt = dt;
  const double k_eff = 1.0 * 1.0 / (2.0 * kR), m_star = 0.5;
  const double w0 = std::sqrt(k_eff / m_star), zeta = nu / (2.0 * w0);
  const double t_contact = M_PI / (w0 * std::sqrt(1.0 - zeta * zeta));
  const double restitution = std::exp(-zeta * M_PI / std::sqrt(1.0 - zeta * zeta));
  for (IntegratorKind integrator : {IntegratorKind::kGear5, IntegratorKind::kVerlet}) {
    s.integrator = integrator;
    World w = make_world(s);
    double t_start = -1.0, t_end = -1.0;
    for (int k = 0; k < 4000 && t_end < 0.0; ++k) {
      REQUIRE(w.step());
      const bool touching = w.contact_count() > 0;
      if (touching && t_start < 0.0) t_start = w.time();
      if (!touching && t_start >= 0.0) t_end = w.time();
    }
    REQUIRE(t_end > 0.0);
    // Contact start and end are seen to within one step each: |error| ≤ 2 dt, 0.2 % of t_contact.
    CHECK(std::abs((t_end - t_start) - t_contact) <= 2.0 * dt);
    // Restitution: integrator error O((ω0 dt)²) ≈ 1e-5 plus the part of a step spent out of
    // contact with forces on: within 0.1 %.
    const double e = (w.velocity(1).x() - w.velocity(0).x()) / (2.0 * v0);
    CHECK(e == Approx(restitution).epsilon(1e-3));
    CHECK(std::abs(w.velocity(0).y()) < 1e-15);
    CHECK(std::abs(w.omega(0)) < 1e-15);
  }
}

TEST_CASE("analytic 3: without viscosity a grain leaves a wall as fast as it came", "[world][analytic]") {
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.51), Vec2(0.0, -0.01)));
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  s.integrator = IntegratorKind::kVerlet;
  s.dt = 0.01;
  World w = make_world(s);
  run(w, 20.0);
  // Against a straight wall the law is conservative and Verlet symplectic: the only error is the
  // O((ω dt)²) ≈ 5e-5 energy wobble of a discontinuous force onset; 1e-4 bounds it.
  CHECK(w.velocity(0).y() == Approx(0.01).epsilon(1e-4));
}

TEST_CASE("analytic 4: below the friction angle a block sticks with ξ_e = m g sin β / k_t",
          "[world][analytic]") {
  const double beta = 0.3, mu = 0.5, g = 1e-3, kt = 0.33;
  REQUIRE(std::tan(beta) < mu);
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5)));
  wall(s, WallSide::kBottom) = fixed_wall(0.0, mu);
  s.gravity = Vec2(g * std::sin(beta), -g * std::cos(beta));
  s.friction = FrictionDef{mu, kt};
  s.viscosity = ViscosityDef{0.5};
  World w = make_world(s);
  run(w, 1500.0);  // the slowest mode (rocking on the tangential spring) decays by e^-30
  const WallContact c = wall_contact(w, 0);
  REQUIRE(c.count == 1);
  // At rest the spring carries the whole tangential load: exact up to round-off of the decay.
  CHECK(std::abs(c.xi_elastic) == Approx(1.0 * g * std::sin(beta) / kt).epsilon(1e-8));
  CHECK(w.velocity(0).norm() < 1e-12);
}

TEST_CASE("analytic 4: above the friction angle a block reaches v∞ = g (sin β − μ cos β) / ν",
          "[world][analytic]") {
  const double beta = 0.3, mu = 0.2, g = 1e-3, nu = 0.2;
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5 - 4.0 * kR * g * std::cos(beta))));
  wall(s, WallSide::kBottom) = fixed_wall(0.0, mu);
  s.gravity = Vec2(g * std::sin(beta), -g * std::cos(beta));
  s.friction = FrictionDef{mu, 0.33};
  s.viscosity = ViscosityDef{nu};
  World w = make_world(s);
  const double v_inf = g * (std::sin(beta) - mu * std::cos(beta)) / nu;
  run(w, 150.0);
  // v(t) = v∞ (1 − e^{−ν t}) for a sliding point mass; the block first sticks on the spring and
  // rocks, a transient that decays as e^{−ν t} too: at t = 150 it is e^{−30} of v∞, so 1e-6
  // bounds what is left.
  CHECK(w.velocity(0).x() == Approx(v_inf).epsilon(1e-6));
  CHECK(wall_contact(w, 0).count == 1);
  bool sliding = false;
  w.for_each_contact([&](const ContactView& v) { sliding = v.sliding; });
  CHECK(sliding);
}

TEST_CASE("analytic 5: a b × h block with large friction tips at tan β = b / h", "[world][analytic]") {
  // A soft contact tilts the block until the overlap's centroid carries the moment: its lever arm
  // falls short of b/2 by about sqrt(A) (A = m g L_c / k_n), which lowers the threshold by ~3 % at
  // this weak gravity (by 30 % at g = 1e-3). ±10 % around b/h is outside that.
  const double b = 0.5, h = 1.0, g = 1e-6, mu = 2.0;
  for (double ratio : {0.9, 1.1}) {  // tan β = ratio × b / h
    const double beta = std::atan(ratio * b / h);
    SceneDef s;
    // Placed at its equilibrium depth, so that no bounce rocks it over early.
    const double depth =
        b * h * g * std::cos(beta) * 4.0 * std::sqrt(b * h / M_PI) / b;  // m g cos β L_c / (k_n b)
    s.grains.push_back(grain(rectangle(b, h), Vec2(0.0, h / 2.0 - depth)));
    wall(s, WallSide::kBottom) = fixed_wall(0.0, mu);
    s.gravity = Vec2(g * std::sin(beta), -g * std::cos(beta));
    s.friction = FrictionDef{mu, 0.33};
    s.viscosity = ViscosityDef{0.2};
    World w = make_world(s);
    run(w, 6000.0);
    INFO("tan beta = " << ratio << " b/h, angle " << w.angle(0));
    if (ratio < 1.0)
      CHECK(std::abs(w.angle(0)) < 0.02);
    else
      CHECK(std::abs(w.angle(0)) > 0.5);
  }
}

TEST_CASE("analytic 6: an aligned lattice of squares under stress has modulus k_n a / L_c",
          "[world][analytic]") {
  const int n = 4;
  const double sigma = 1e-3, a = 1.0;
  SceneDef s;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      s.grains.push_back(grain(rectangle(a, a), Vec2(a * (c + 0.5), a * (r + 0.5))));
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  wall(s, WallSide::kLeft) = fixed_wall(0.0);
  wall(s, WallSide::kTop) = stress_wall(n * a, sigma, 4.0);
  wall(s, WallSide::kRight) = stress_wall(n * a, sigma, 4.0);
  s.viscosity = ViscosityDef{0.5};
  // Gear-5 is only stable for damping rates γ dt ≲ 0.15; the rotational damping of a square with
  // four contacts is ≈ 9 ν, so dt = 0.02 (see World's time-step advice).
  s.dt = 0.02;
  World w = make_world(s);
  run(w, 1500.0);
  // Each row carries σ H / n; interior face contacts: strain ε = 1 − spacing / a.
  const double height = w.wall(WallSide::kTop).position - w.wall(WallSide::kBottom).position;
  const double stress_per_contact = sigma * height / n / a;
  const double spacing = w.position(6).x() - w.position(5).x();  // two interior grains of row 1
  const double strain = 1.0 - spacing / a;
  const double modulus = 1.0 * a / (2.0 * kR);  // L_c = 2R between equal grains
  double fn = 0.0;
  w.for_each_contact([&](const ContactView& v) {
    if (v.i == 5 && v.j == 6) fn = v.fn;
  });
  // The contact itself: stress fn / a over the strain of the centroid spacing. The corner overlaps
  // of diagonal neighbours (area δ², δ ≈ 1e-3) shift the grains by O(δ²): 1e-4 relative.
  CHECK(fn / a / strain == Approx(modulus).epsilon(1e-4));
  // The applied stress: diagonal neighbours overlap at their corners (area δ² against the face's
  // a δ) and carry a share of order δ / a ≈ 1e-3 of the load, so 3e-3.
  CHECK(stress_per_contact / strain == Approx(modulus).epsilon(3e-3));
  // And the walls carry what they apply.
  CHECK(w.wall(WallSide::kRight).contact_force == Approx(sigma * height).epsilon(1e-8));
}
