// Small scene builders for the engine tests (the shipped TOML scenes are tested by the CLI checks).
#pragma once

#include <vector>

#include "ratchet/sim/geometry/voronoi.h"
#include "ratchet/sim/world/scene_def.h"

namespace ratchet::testing {

inline ConvexPolygon rectangle(double b, double h) {
  const std::vector<Vec2> v{{-b / 2, -h / 2}, {b / 2, -h / 2}, {b / 2, h / 2}, {-b / 2, h / 2}};
  return ConvexPolygon::from_vertices(v).value();
}

inline GrainDef grain(const ConvexPolygon& shape, Vec2 position, Vec2 velocity = Vec2::Zero(),
                      double angle = 0.0, double omega = 0.0) {
  GrainDef g;
  g.shape = shape;
  g.position = position;
  g.velocity = velocity;
  g.angle = angle;
  g.omega = omega;
  return g;
}

inline WallDef fixed_wall(double position, double friction = 0.0) {
  WallDef w;
  w.position = position;
  w.friction = friction;
  return w;
}

inline WallDef stress_wall(double position, double stress, double mass) {
  WallDef w;
  w.mode = WallMode::kStress;
  w.position = position;
  w.stress = stress;
  w.mass = mass;
  return w;
}

inline std::optional<WallDef>& wall(SceneDef& s, WallSide side) {
  return s.walls[static_cast<int>(side)];
}

/// A small Voronoi packing in a box: gravity, friction, viscosity and stress-controlled top and
/// right walls — every effect at once, for determinism, skin and checkpoint tests.
inline SceneDef voronoi_box(int nx, int ny, std::uint64_t seed, double spread = 0.02) {
  VoronoiDef vd;
  vd.nx = nx, vd.ny = ny, vd.seed = seed;
  const VoronoiSample sample = make_voronoi_sample(vd).value();
  SceneDef s;
  const Vec2 centre(nx / 2.0, ny / 2.0);
  for (std::size_t i = 0; i < sample.grains.size(); ++i)
    s.grains.push_back(grain(sample.grains[i], centre + (1.0 + spread) * (sample.centroids[i] - centre)));
  const double margin = spread * nx / 2.0 + 0.01;
  wall(s, WallSide::kBottom) = fixed_wall(-margin);
  wall(s, WallSide::kLeft) = fixed_wall(-margin);
  wall(s, WallSide::kTop) = stress_wall(ny + margin, 1e-3, nx);
  wall(s, WallSide::kRight) = stress_wall(nx + margin, 1e-3, ny);
  s.gravity = Vec2(0.0, -1e-4);
  s.friction = FrictionDef{};
  s.viscosity = ViscosityDef{};
  s.dt = 0.05;
  return s;
}

}  // namespace ratchet::testing
