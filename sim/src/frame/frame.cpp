// make_frame: a World snapshot for renderers and recorders (sim/frame.h).
#include "ratchet/sim/frame.h"

#include <algorithm>
#include <cmath>

#include "ratchet/sim/world/world.h"

namespace ratchet {

std::array<double, 4> Frame::bounds() const {
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    for (const Vec2& p : vertices(static_cast<int>(i))) {
      xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
    }
  }
  if (grains.empty()) xmin = ymin = 0.0, xmax = ymax = 1.0;
  if (walls[static_cast<int>(WallSide::kLeft)]) xmin = *walls[static_cast<int>(WallSide::kLeft)];
  if (walls[static_cast<int>(WallSide::kRight)]) xmax = *walls[static_cast<int>(WallSide::kRight)];
  if (walls[static_cast<int>(WallSide::kBottom)]) ymin = *walls[static_cast<int>(WallSide::kBottom)];
  if (walls[static_cast<int>(WallSide::kTop)]) ymax = *walls[static_cast<int>(WallSide::kTop)];
  return {xmin, ymin, xmax, ymax};
}

std::vector<Vec2> Frame::vertices(int i) const {
  const FrameGrain& g = grains[static_cast<std::size_t>(i)];
  const Pose pose = Pose::from(g.position, g.angle);
  std::vector<Vec2> out;
  for (const Vec2& v : (*shapes)[static_cast<std::size_t>(i)].vertices()) out.push_back(pose.to_world(v));
  return out;
}

void derive_grain_fields(Frame& f) {
  std::vector<Mat2> moment(f.grains.size(), Mat2::Zero());
  for (FrameGrain& g : f.grains) g.coordination = 0;
  for (const FrameContact& c : f.contacts) {
    const auto i = static_cast<std::size_t>(c.i);
    const Vec2 force = c.fn * c.normal + c.ft * c.tangent();  // on i
    moment[i] += (c.point - f.grains[i].position) * force.transpose();
    if (c.wall >= 0) continue;
    const auto j = static_cast<std::size_t>(c.j);
    ++f.grains[i].coordination, ++f.grains[j].coordination;
    moment[j] -= (c.point - f.grains[j].position) * force.transpose();
  }
  for (std::size_t i = 0; i < f.grains.size(); ++i)
    f.grains[i].mean_stress = -0.5 * moment[i].trace() / (*f.shapes)[i].area();
}

std::shared_ptr<const std::vector<ConvexPolygon>> share_shapes(const World& world) {
  auto shapes = std::make_shared<std::vector<ConvexPolygon>>();
  shapes->reserve(static_cast<std::size_t>(world.grain_count()));
  for (int i = 0; i < world.grain_count(); ++i) shapes->push_back(world.shape(i));
  return shapes;
}

Frame make_frame(const World& world, const FrameReference& ref,
                 std::shared_ptr<const std::vector<ConvexPolygon>> shapes) {
  Frame f;
  const int n = world.grain_count();
  const auto un = static_cast<std::size_t>(n);
  f.step = world.step_count();
  f.time = world.time();
  f.shapes = shapes ? std::move(shapes) : share_shapes(world);
  f.friction = world.has_tangential_memory();
  f.grains.resize(un);
  for (int i = 0; i < n; ++i) {
    FrameGrain& g = f.grains[static_cast<std::size_t>(i)];
    g.position = world.position(i), g.angle = world.angle(i);
    if (ref.positions.size() == un) g.displacement = g.position - ref.positions[static_cast<std::size_t>(i)];
    if (ref.angles.size() == un) g.rotation = g.angle - ref.angles[static_cast<std::size_t>(i)];
  }
  for (int k = 0; k < kWallCount; ++k)
    if (world.has_wall(static_cast<WallSide>(k)))
      f.walls[static_cast<std::size_t>(k)] = world.wall(static_cast<WallSide>(k)).position;

  // Per-grain stress moment Σ r ⊗ f (r from the centroid to the contact point).
  std::vector<Mat2> moment(un, Mat2::Zero());
  world.for_each_contact([&](const ContactView& c) {
    FrameContact fc;
    fc.i = c.i, fc.j = c.j, fc.wall = c.wall;
    fc.point = c.point, fc.normal = c.normal, fc.fn = c.fn, fc.ft = c.ft;
    fc.xi = c.plastic_slip(), fc.sliding = c.sliding;
    if (c.wall < 0) {
      ++f.grains[static_cast<std::size_t>(c.i)].coordination;
      ++f.grains[static_cast<std::size_t>(c.j)].coordination;
      moment[static_cast<std::size_t>(c.j)] +=
          (c.point - f.grains[static_cast<std::size_t>(c.j)].position) * (-c.force).transpose();
      if (!ref.xi_at_cycle_start.empty()) {
        const std::uint64_t key = pair_key(c.i, c.j);
        auto it = std::lower_bound(
            ref.xi_at_cycle_start.begin(), ref.xi_at_cycle_start.end(), key,
            [](const std::pair<std::uint64_t, double>& e, std::uint64_t k) { return e.first < k; });
        if (it != ref.xi_at_cycle_start.end() && it->first == key) fc.dxi_cycle = fc.xi - it->second;
      }
    }
    moment[static_cast<std::size_t>(c.i)] +=
        (c.point - f.grains[static_cast<std::size_t>(c.i)].position) * c.force.transpose();
    f.contacts.push_back(fc);
  });
  for (int i = 0; i < n; ++i) {
    const Mat2& m = moment[static_cast<std::size_t>(i)];
    f.grains[static_cast<std::size_t>(i)].mean_stress = -0.5 * m.trace() / world.shape(i).area();
  }
  f.strain_set.assign(ref.strain_set.begin(), ref.strain_set.end());
  f.hud = ref.hud;
  return f;
}

}  // namespace ratchet
