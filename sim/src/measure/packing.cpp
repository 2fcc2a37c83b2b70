// Packing measurements (sim/measure/packing.h).
#include "ratchet/sim/measure/packing.h"

#include "ratchet/sim/world/world.h"

namespace ratchet {

PackingReading measure_packing(const World& world) {
  PackingReading r;
  const auto pos = [&](WallSide s) { return world.has_wall(s) ? world.wall(s).position : 0.0; };
  r.width = pos(WallSide::kRight) - pos(WallSide::kLeft);
  r.height = pos(WallSide::kTop) - pos(WallSide::kBottom);
  r.box_area = r.width * r.height;
  r.grains = world.grain_count();
  for (int i = 0; i < r.grains; ++i) r.grain_area += world.shape(i).area();
  world.for_each_contact([&](const ContactView& c) {
    r.overlap_area += c.area;
    if (c.wall >= 0) return;
    ++r.contacts;
    r.sliding += c.sliding;
  });
  r.phi = (r.grain_area - r.overlap_area) / r.box_area;
  r.coordination = r.grains > 0 ? 2.0 * r.contacts / r.grains : 0.0;
  r.sliding_fraction = r.contacts > 0 ? static_cast<double>(r.sliding) / r.contacts : 0.0;
  return r;
}

}  // namespace ratchet
