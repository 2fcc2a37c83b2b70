// sim::Frame: an immutable snapshot of a simulation, handed out at a cadence to whatever draws or
// records it (ARCHITECTURE.md: render/ depends on Frame and on nothing else of sim). A Frame owns
// its data (copies), so it can cross a queue to another thread while the World steps on.
//
// [SECTION] index
//   FrameGrain    one grain: placement, shape, per-grain quantities a renderer can colour by
//   FrameContact  one contact: point, normal, forces, memory, its plastic slip change per cycle
//   FrameHud      protocol and measurement readings for a head-up display
//   Frame         all of it, plus the walls, the box and the central strain set
//   make_frame    builds a Frame from a World
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ratchet/sim/core/math.h"
#include "ratchet/sim/geometry/polygon.h"

namespace ratchet {

class World;

struct FrameGrain {
  Vec2 position = Vec2::Zero();      ///< centroid (unit: ℓ)
  double angle = 0.0;                ///< body-frame orientation (unit: rad)
  Vec2 displacement = Vec2::Zero();  ///< since the frame's reference (unit: ℓ); 0 without one
  double rotation = 0.0;             ///< angle − reference angle (unit: rad); 0 without one
  int coordination = 0;              ///< grain–grain contacts of this grain
  /// Mean stress inside the grain, −tr(σ)/2 with σ = (1/A) Σ_c r_c ⊗ f_c over its contacts
  /// (compression positive, unit: k_n).
  double mean_stress = 0.0;
};

struct FrameContact {
  int i = 0;
  int j = 0;                   ///< the other grain, or −1 − side for a wall
  int wall = -1;               ///< WallSide as int for a grain–wall contact, −1 for grain–grain
  Vec2 point = Vec2::Zero();   ///< overlap centroid (unit: ℓ)
  Vec2 normal = Vec2::Zero();  ///< unit normal, force on i along +normal
  double fn = 0.0;             ///< elastic normal force (unit: k_n ℓ), ≥ 0
  double ft = 0.0;             ///< elastic tangential force along t = ẑ × n (unit: k_n ℓ)
  double xi = 0.0;             ///< accumulated plastic slip ξ = ξ_total − ξ_elastic (unit: ℓ)
  bool sliding = false;
  /// Change of ξ over the last complete cycle, ξ_{N+1} − ξ_N (unit: ℓ); NaN when unknown (the
  /// contact did not exist at the last cycle's start, or the frame is not from a cycling stage).
  double dxi_cycle = std::numeric_limits<double>::quiet_NaN();
  Vec2 tangent() const { return Vec2(-normal.y(), normal.x()); }
};

/// What a head-up display shows. Fields without a value are not known for this frame.
struct FrameHud {
  std::string stage;  ///< protocol stage name ("" outside a protocol)
  int cycle = -1;     ///< current cycle (0-based), −1 outside cycling
  double t_over_t0 = std::numeric_limits<double>::quiet_NaN();       ///< time in the stage / t0
  double sigma1_over_p0 = std::numeric_limits<double>::quiet_NaN();  ///< applied vertical stress / p0
  double gamma = std::numeric_limits<double>::quiet_NaN();           ///< shear strain γ = ε1 − ε2
  double phi = std::numeric_limits<double>::quiet_NaN();             ///< volume fraction Φ
  /// What FrameGrain::displacement and rotation are measured from, for the colour bar ("the start
  /// of cycling (N = 0)", "step 0"); "" when unknown.
  std::string reference;
};

struct Frame {
  std::int64_t step = 0;
  double time = 0.0;  ///< (unit: t_s)
  /// Grain shapes in the body frame (centroid at the origin), shared between frames of one run.
  std::shared_ptr<const std::vector<ConvexPolygon>> shapes;
  std::vector<FrameGrain> grains;
  /// Wall lines, indexed by WallSide (bottom, top: y; left, right: x); absent = no wall there.
  std::array<std::optional<double>, 4> walls;
  std::vector<FrameContact> contacts;  ///< grain–grain first (key order), then grain–wall
  std::vector<int> strain_set;         ///< grain ids of the central strain set (may be empty)
  FrameHud hud;
  /// Whether the scene gives any contact a Coulomb limit (grain–grain or wall friction). Without
  /// one no contact can slide: the panel then neither counts sliding contacts nor keys them.
  bool friction = true;

  /// The box the walls enclose, or the grains' bounding box where a wall is missing.
  std::array<double, 4> bounds() const;  ///< {xmin, ymin, xmax, ymax} (unit: ℓ)
  /// World-frame vertices of grain i (counter-clockwise).
  std::vector<Vec2> vertices(int i) const;
};

/// What a Frame is measured against. All optional.
struct FrameReference {
  std::span<const Vec2> positions;  ///< reference centroids for displacement (size n, or empty)
  std::span<const double> angles;   ///< reference angles for rotation (size n, or empty)
  /// ξ of each grain–grain contact at the start of the last complete cycle, by pair key
  /// (key = (i << 32) | j, i < j), sorted by key; used for FrameContact::dxi_cycle.
  std::span<const std::pair<std::uint64_t, double>> xi_at_cycle_start;
  std::span<const int> strain_set;
  FrameHud hud;
};

/// Snapshots a World (the forces of its last step). `shapes` may be passed to share one copy of
/// the shapes between frames; when null, the frame copies them.
Frame make_frame(const World& world, const FrameReference& ref = {},
                 std::shared_ptr<const std::vector<ConvexPolygon>> shapes = nullptr);

/// Sets each grain's coordination and mean stress from the frame's contacts, with the elastic
/// forces f_n n + f_t t (for a Frame read back from tables, which do not hold the viscous part).
void derive_grain_fields(Frame& frame);

/// The shapes of a world, to share between its frames.
std::shared_ptr<const std::vector<ConvexPolygon>> share_shapes(const World& world);

/// The pair key used by FrameReference (i < j).
inline std::uint64_t pair_key(int i, int j) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) | static_cast<std::uint32_t>(j);
}

}  // namespace ratchet
