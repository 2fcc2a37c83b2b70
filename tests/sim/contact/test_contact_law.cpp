// The contact law against its definition (MODEL.md, Contact), step by step.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "ratchet/sim/contact/contact_law.h"

using namespace ratchet;

namespace {
ContactState state(double area, Vec2 v) {
  ContactState s;
  s.normal = Vec2(0.0, 1.0);
  s.tangent = perp(s.normal);  // (−1, 0)
  s.area = area;
  s.inv_length = 1.0 / 2.0;  // L_c = 2
  s.reduced_mass = 0.5;
  s.velocity = v;
  return s;
}
}  // namespace

TEST_CASE("contact law: normal force is k_n A / L_c along the normal", "[contact]") {
  ContactLaw<false, false> law{{2.0, 0.5, 0.3, 0.0}};
  ContactMemory mem;
  const ContactForce f = law(state(0.01, Vec2(3.0, -4.0)), 0.1, mem);
  CHECK(f.fn == Approx(2.0 * 0.01 / 2.0).epsilon(1e-15));
  CHECK(f.force == f.fn * Vec2(0.0, 1.0));  // no tangential and no viscous part in this kernel
  CHECK(mem.xi_elastic == 0.0);
  CHECK(mem.xi_total == 0.0);
}

TEST_CASE("contact law: f_n and the Coulomb limit are the quotients to within two roundings", "[contact]") {
  // The law multiplies by 1/L_c and μ/k_t (off each contact's chain of latencies) instead of
  // dividing: two roundings, the reciprocal's and the product's, so a relative error of at most
  // 2u (u = 2⁻⁵³) against the exact k_n A / L_c (of the rounded k_n A) and μ f_n / k_t, taken in
  // long double (2⁻⁶⁴). Areas and lengths over the ranges contacts reach.
  constexpr double u = 0x1p-53;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> r(0.0, 1.0);
  double worst_fn = 0.0, worst_limit = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const double kn = std::pow(10.0, 2.0 * r(rng) - 1.0), kt = kn * (0.1 + r(rng)), mu = 0.05 + r(rng);
    ContactLaw<true, false> law{{kn, kt, mu, 0.0}};
    ContactState s = state(std::pow(10.0, -8.0 * r(rng)), Vec2(1e9, 0.0));  // sliding at once
    const double length = std::pow(10.0, 3.0 * r(rng) - 2.0);
    s.inv_length = 1.0 / length;
    ContactMemory mem;
    const ContactForce f = law(s, 1.0, mem);
    const long double fn = static_cast<long double>(kn * s.area) / length;
    worst_fn = std::max(worst_fn, static_cast<double>(std::fabs(f.fn - fn) / fn));
    REQUIRE(mem.sliding);  // ξ_e is the limit of the law's f_n
    const long double limit = static_cast<long double>(mu) * f.fn / kt;
    worst_limit =
        std::max(worst_limit, static_cast<double>(std::fabs(std::fabs(mem.xi_elastic) - limit) / limit));
  }
  INFO("relative errors: f_n " << worst_fn / u << " u, the limit " << worst_limit / u << " u");
  CHECK(worst_fn <= 2.001 * u);
  CHECK(worst_limit <= 2.001 * u);
  CHECK(worst_fn > 0.0);  // it does round, so the bound is what is tested
}

TEST_CASE("contact law: the tangential spring sticks below the Coulomb limit", "[contact]") {
  const ContactParams p{1.0, 0.33, 0.25, 0.0};
  ContactLaw<true, false> law{p};
  ContactMemory mem;
  // Tangent is (−1, 0): a velocity (−0.001, 0) is v_t = +0.001.
  const ContactState s = state(0.02, Vec2(-0.001, 0.0));
  const double fn = p.kn * 0.02 / 2.0;    // 0.01
  const double limit = p.mu * fn / p.kt;  // ξ_e at which it slides: 0.0075757…
  const double dt = 0.1;
  int steps = 0;
  while ((steps + 1) * 0.001 * dt < limit) {
    const ContactForce f = law(s, dt, mem);
    ++steps;
    CHECK_FALSE(mem.sliding);
    CHECK(mem.xi_elastic == Approx(steps * 0.001 * dt).epsilon(1e-12));
    CHECK(f.ft == Approx(-p.kt * mem.xi_elastic).epsilon(1e-15));
    CHECK(std::abs(f.ft) < p.mu * f.fn);
  }
  CHECK(mem.plastic_slip() == Approx(0.0).margin(1e-15));  // all displacement elastic so far
  // One more step crosses the limit: it slides, |f_t| = μ f_n, and the excess becomes plastic.
  const ContactForce f = law(s, dt, mem);
  CHECK(mem.sliding);
  CHECK(std::abs(f.ft) == Approx(p.mu * f.fn).epsilon(1e-14));
  CHECK(mem.xi_elastic == Approx(limit).epsilon(1e-14));
  CHECK(mem.plastic_slip() == Approx((steps + 1) * 0.001 * dt - limit).epsilon(1e-9));
  // Reversing: the spring unloads elastically (no new slip) until it passes −limit.
  const ContactState back = state(0.02, Vec2(0.001, 0.0));
  const double slip = mem.plastic_slip();
  law(back, dt, mem);
  CHECK_FALSE(mem.sliding);
  CHECK(mem.plastic_slip() == Approx(slip).epsilon(1e-12));
}

TEST_CASE("contact law: viscous force is −m* ν v_c in both components", "[contact]") {
  ContactLaw<false, true> law{{1.0, 0.33, 0.25, 0.1}};
  ContactMemory mem;
  const Vec2 v(0.3, -0.2);
  const ContactForce f = law(state(0.01, v), 0.1, mem);
  const Vec2 expect = f.fn * Vec2(0.0, 1.0) - 0.5 * 0.1 * v;
  CHECK((f.force - expect).norm() <= 1e-15);
}

TEST_CASE("contact law: the Coulomb limit bounds only the elastic part", "[contact]") {
  ContactLaw<true, true> law{{1.0, 0.33, 0.25, 0.1}};
  ContactMemory mem;
  const ContactState s = state(0.01, Vec2(-5.0, 0.0));  // fast sliding
  const ContactForce f = law(s, 0.1, mem);
  CHECK(mem.sliding);
  CHECK(std::abs(f.ft) == Approx(0.25 * f.fn).epsilon(1e-14));
  // Total tangential force = elastic (capped) + viscous (uncapped): exceeds μ f_n.
  CHECK(std::abs(f.force.dot(s.tangent)) > 0.25 * f.fn);
}
