// The contact law of MODEL.md (Contact), as a small value type that the contact loop evaluates
// (HOOMD's evaluator pattern): a new law is a new evaluator, not an edit of the loop.
//
// Effects are template switches, so a scene without friction or viscosity gets a kernel without
// them — no per-contact branch, and (without friction) no tangential memory to carry.
#pragma once

#include <cmath>

#include "ratchet/sim/core/math.h"

namespace ratchet {

/// Contact parameters. Units: dimensionless with ℓ = ρ = k_n = 1 (MODEL.md).
struct ContactParams {
  double kn = 1.0;   ///< normal stiffness, a 2D stiffness (unit: k_n, a pressure)
  double kt = 0.33;  ///< tangential stiffness (unit: k_n)
  double mu = 0.25;  ///< Coulomb friction coefficient (dimensionless)
  double nu = 0.1;   ///< viscous damping rate ν = 1/t_r (unit: 1/t_s)
};

/// What a contact remembers from step to step (MODEL.md: ξ_e, ∫ v_t dt, sliding flag). Created at
/// zero when the overlap opens, dropped when it closes. Scalars along the contact tangent t, so the
/// spring keeps its value when the contact line turns.
struct ContactMemory {
  double xi_elastic = 0.0;  ///< elastic tangential displacement ξ_e (unit: ℓ)
  double xi_total = 0.0;    ///< total tangential displacement ∫ v_t dt (unit: ℓ)
  bool sliding = false;     ///< the Coulomb limit was reached in the last update
  /// As created: no displacement, not sliding (the bits of ContactMemory{}, −0.0 included).
  bool is_zero() const {
    return std::signbit(xi_elastic) == 0 && xi_elastic == 0.0 && std::signbit(xi_total) == 0 &&
           xi_total == 0.0 && !sliding;
  }
  /// The contact's plastic slip ξ = (ξ_tot − ξ_e)/ℓ (MODEL.md; ℓ = 1 here).
  double plastic_slip() const { return xi_total - xi_elastic; }
};

/// The geometry and kinematics of one contact in one step.
struct ContactState {
  Vec2 normal;                   ///< unit normal, force on the first body along +normal
  Vec2 tangent;                  ///< ẑ × normal
  double area = 0.0;             ///< overlap area A (unit: ℓ²)
  double inv_length = 1.0;       ///< 1/L_c, the characteristic length's reciprocal (unit: 1/ℓ)
  double reduced_mass = 1.0;     ///< m* = m_i m_j / (m_i + m_j) (unit: ρ ℓ²)
  Vec2 velocity = Vec2::Zero();  ///< relative velocity of the first body at the contact point, v_c
};

/// The force on the first body (the second gets the opposite, at the same point).
struct ContactForce {
  Vec2 force = Vec2::Zero();
  double fn = 0.0;  ///< elastic normal force k_n A / L_c (≥ 0)
  double ft = 0.0;  ///< elastic tangential force −k_t ξ_e
};

/// Evaluates the law and advances the tangential memory by one step of length dt.
template <bool kFriction, bool kViscous>
struct ContactLaw {
  ContactParams p;
  double mu_over_kt = p.mu / p.kt;  ///< μ/k_t, the Coulomb limit of ξ_e per unit f_n

  ContactForce operator()(const ContactState& s, double dt, ContactMemory& mem) const {
    ContactForce out;
    // k_n A / L_c and μ f_n / k_t as products with reciprocals: 1/L_c (the caller's, one per pair
    // and neighbour list) and μ/k_t (one per law) do not wait for the overlap, nor cost a division
    // per contact. bench step, one thread: contacts 86–89 → 83–84 µs a step when the divisions
    // left each contact's chain of latencies (the area, then f_n, the Coulomb limit, the spring).
    // Two roundings instead of one: within 2u (u = 2⁻⁵³) of the quotients (tested).
    out.fn = p.kn * s.area * s.inv_length;
    out.force = out.fn * s.normal;
    if constexpr (kFriction) {
      // Paper Eq. 1 read as the usual update: trial ξ* = ξ_e + v_t Δt, capped at the Coulomb limit.
      const double vt = s.velocity.dot(s.tangent);
      const double trial = mem.xi_elastic + vt * dt;
      const double limit = out.fn * mu_over_kt;
      mem.sliding = std::abs(trial) > limit;
      mem.xi_elastic = mem.sliding ? std::copysign(limit, trial) : trial;
      mem.xi_total += vt * dt;
      out.ft = -p.kt * mem.xi_elastic;
      out.force += out.ft * s.tangent;
    }
    if constexpr (kViscous) out.force -= s.reduced_mass * p.nu * s.velocity;  // both components
    return out;
  }
};

}  // namespace ratchet
