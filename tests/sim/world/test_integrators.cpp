// Measured convergence order of Gear-5 and velocity Verlet on a smooth contact problem, against
// the closed form: a unit square pressed on a wall by gravity, oscillating about its equilibrium
// overlap without ever leaving it. Face-on, the overlap is w·δ, so the force is linear in the
// depth and the motion is the damped harmonic oscillator
//   y'' = −ω² (y − y_eq) − ν y',  ω² = k_n w / (L_c m),  L_c = 4R.
#include <catch2/catch.hpp>
#include <cmath>

#include "ratchet/sim/world/world.h"
#include "support/scenes.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {

struct Oscillator {
  double g = 1e-3, nu = 0.05;
  double lc = 4.0 * std::sqrt(1.0 / M_PI);
  double w2 = 1.0 / lc;        // k_n w / (L_c m), w = m = k_n = 1
  double y_eq = 0.5 - g * lc;  // overlap m g L_c / k_n, depth = area / w
  double a0 = 0.5 * g * lc;    // start half the equilibrium depth above y_eq
  double y(double t) const {   // y(0) = y_eq + a0, y'(0) = 0
    const double wd = std::sqrt(w2 - nu * nu / 4.0);
    return y_eq + a0 * std::exp(-nu * t / 2.0) * (std::cos(wd * t) + nu / (2.0 * wd) * std::sin(wd * t));
  }
};

double error_at(IntegratorKind integrator, double dt, double viscosity) {
  Oscillator o;
  o.nu = viscosity;
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, o.y_eq + o.a0)));
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  s.gravity = Vec2(0.0, -o.g);
  if (viscosity > 0.0) s.viscosity = ViscosityDef{viscosity};
  s.integrator = integrator;
  s.dt = dt;
  World w = World::create(s).value();
  const double t_end = 20.0;
  REQUIRE(w.advance(std::llround(t_end / dt)));
  return std::abs(w.position(0).y() - o.y(t_end)) / o.a0;
}

double order(IntegratorKind integrator, double dt, double viscosity) {
  const double e1 = error_at(integrator, dt, viscosity), e2 = error_at(integrator, dt / 2.0, viscosity);
  INFO("errors " << e1 << " at dt = " << dt << ", " << e2 << " at dt/2");
  REQUIRE(e2 > 0.0);
  return std::log2(e1 / e2);
}

}  // namespace

TEST_CASE("integrators: velocity Verlet converges with order 2", "[world][integrators]") {
  // Theory: 2, with or without velocity-dependent forces (they are evaluated with v + a dt).
  // Margin ±0.2: the ratio at dt = 0.2 / 0.1 (ω dt ≈ 0.13) is still slightly pre-asymptotic.
  CHECK(order(IntegratorKind::kVerlet, 0.2, 0.0) == Approx(2.0).margin(0.2));
  CHECK(order(IntegratorKind::kVerlet, 0.2, 0.05) == Approx(2.0).margin(0.2));
}

TEST_CASE("integrators: Gear-5 converges with order 5", "[world][integrators]") {
  // Theory: the six-value Gear predictor–corrector is of fifth order (local error O(dt⁶)), for
  // velocity-dependent forces too with these coefficients, provided the higher derivatives start
  // right: World estimates them at t = 0 (with zeros the measured order drops to 2 once a viscous
  // force is present). Margin ±0.4 around 5 at dt = 0.2 / 0.1 (measured 5.16 and 5.04), and
  // Gear must be far more accurate than Verlet at the same dt.
  CHECK(order(IntegratorKind::kGear5, 0.2, 0.0) == Approx(5.0).margin(0.4));
  CHECK(order(IntegratorKind::kGear5, 0.2, 0.05) == Approx(5.0).margin(0.4));
  CHECK(error_at(IntegratorKind::kGear5, 0.1, 0.05) < 1e-3 * error_at(IntegratorKind::kVerlet, 0.1, 0.05));
}
