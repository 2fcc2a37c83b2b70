// What a scene asks for, as plain validated structs (ARCHITECTURE.md: app's scene loader fills a
// SceneDef, sim builds a World from it). Units: dimensionless with ℓ = ρ = k_n = 1 (MODEL.md), so
// times are in t_s = ℓ·sqrt(ρ/k_n), forces in k_n ℓ, stresses in k_n.
//
// Effects on demand: every effect is a std::optional (or an empty list). An effect that is not set
// is not in the model at all: World allocates nothing for it and its contact loop is a kernel
// instantiation without it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ratchet/sim/core/math.h"
#include "ratchet/sim/geometry/polygon.h"

namespace ratchet {

enum class IntegratorKind : std::uint8_t {
  kGear5,   ///< Gear fifth-order predictor–corrector (MODEL.md, Integrators)
  kVerlet,  ///< velocity Verlet
};

/// One grain: its shape (body frame, centroid at the origin) and its initial state.
struct GrainDef {
  ConvexPolygon shape;
  Vec2 position = Vec2::Zero();  ///< centroid (unit: ℓ)
  double angle = 0.0;            ///< orientation of the body frame (unit: rad)
  Vec2 velocity = Vec2::Zero();  ///< centroid velocity (unit: ℓ/t_s)
  double omega = 0.0;            ///< angular velocity (unit: rad/t_s)
};

enum class WallSide : std::uint8_t { kBottom = 0, kTop = 1, kLeft = 2, kRight = 3 };
inline constexpr int kWallCount = 4;
const char* to_string(WallSide side);

enum class WallMode : std::uint8_t {
  kFixed,     ///< does not move
  kVelocity,  ///< moves at a prescribed velocity
  kStress,    ///< one normal degree of freedom, driven by an applied stress (MODEL.md, Walls)
};
const char* to_string(WallMode mode);

/// One of the four box walls. A wall is the solid half-plane beyond its line: below y = position
/// (bottom), above (top), left of x = position (left), right of it (right).
struct WallDef {
  WallMode mode = WallMode::kFixed;
  double position = 0.0;  ///< the wall line: y for bottom/top, x for left/right (unit: ℓ)
  double velocity = 0.0;  ///< kVelocity: along +x or +y, whatever the side (unit: ℓ/t_s)
  /// kStress: the normal stress pushing the wall into the box (unit: k_n). The applied force is
  /// stress × the current length of the wall (the distance between the two walls across it).
  double stress = 0.0;
  double mass = 20.0;     ///< kStress: wall mass (unit: ρ ℓ²); MODEL.md: about one row of grains
  double friction = 0.0;  ///< Coulomb coefficient of grain–wall contacts; 0 = frictionless wall
};

/// Tangential contact force (MODEL.md, paper Eq. 1). Absent = frictionless grain–grain contacts.
struct FrictionDef {
  double mu = 0.25;  ///< Coulomb coefficient (dimensionless)
  double kt = 0.33;  ///< tangential stiffness (unit: k_n)
};

/// Viscous damping f_v = −m* ν v_c at every contact, and −M ν v for stress-controlled walls.
struct ViscosityDef {
  double nu = 0.1;  ///< damping rate ν = 1/t_r (unit: 1/t_s)
};

/// Limits of numerical health (MODEL.md; brief: stop with a message, never run on with garbage).
struct HealthDef {
  /// A contact whose overlap area exceeds this fraction of the smaller grain's area is deeper than
  /// the model allows (the overlap-area law is meant for small overlaps).
  double max_overlap_fraction = 0.2;
  /// Runaway: mean kinetic energy per grain above this (unit: k_n ℓ²). A grain with this much
  /// kinetic energy moves about its own size per t_s.
  double max_kinetic_energy = 0.5;
  /// Health is checked every this many steps (non-finite values are caught at the next check).
  int check_every = 16;
};

/// The whole model and its initial state.
struct SceneDef {
  std::string name;

  double density = 1.0;  ///< grain density ρ (unit: ρ)
  double kn = 1.0;       ///< normal stiffness (unit: k_n, a 2D stiffness)

  std::vector<GrainDef> grains;
  std::array<std::optional<WallDef>, kWallCount> walls;  ///< indexed by WallSide

  // Effects: absent = not simulated.
  std::optional<Vec2> gravity;  ///< (unit: ℓ/t_s²)
  std::optional<FrictionDef> friction;
  std::optional<ViscosityDef> viscosity;

  IntegratorKind integrator = IntegratorKind::kGear5;
  double dt = 0.05;   ///< time step (unit: t_s)
  double skin = 0.1;  ///< neighbour-list skin (unit: ℓ); results do not depend on it
  HealthDef health;
};

/// Checks what the loader cannot see field by field (walls that need their neighbours, dt > 0, …).
/// Returns an empty string when the definition is valid, otherwise one line saying what is wrong.
std::string validate(const SceneDef& scene);

/// Whether a wall of the scene has friction (grain–wall contacts with a Coulomb limit and memory).
inline bool has_wall_friction(const SceneDef& scene) {
  for (const std::optional<WallDef>& w : scene.walls)
    if (w && w->friction > 0.0) return true;
  return false;
}

/// A stable 64-bit hash of everything in the definition that determines a trajectory; checkpoints
/// carry it so that a checkpoint is only resumed with the scene it was written from.
std::uint64_t scene_hash(const SceneDef& scene);

}  // namespace ratchet
