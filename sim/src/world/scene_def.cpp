#include "ratchet/sim/world/scene_def.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>

namespace ratchet {

const char* to_string(WallSide side) {
  switch (side) {
    case WallSide::kBottom:
      return "bottom";
    case WallSide::kTop:
      return "top";
    case WallSide::kLeft:
      return "left";
    case WallSide::kRight:
      return "right";
  }
  return "?";
}

const char* to_string(WallMode mode) {
  switch (mode) {
    case WallMode::kFixed:
      return "fixed";
    case WallMode::kVelocity:
      return "velocity";
    case WallMode::kStress:
      return "stress";
  }
  return "?";
}

namespace {
bool finite(const Vec2& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}
}  // namespace

std::string validate(const SceneDef& s) {
  std::ostringstream why;
  if (!(s.density > 0.0) || !std::isfinite(s.density)) return "density must be a positive number";
  if (!(s.kn > 0.0) || !std::isfinite(s.kn)) return "kn must be a positive number";
  if (!(s.dt > 0.0) || !std::isfinite(s.dt)) return "dt must be a positive number";
  // A step is about a sixtieth of a contact's period at dt = 0.1 t_s; a billionth of a period adds
  // nothing, and Gear-5's scaled derivatives (dt⁵ / 120 · x⁽⁵⁾) go to zero in doubles long before.
  if (s.dt < 1e-9) {
    why << "dt must be at least 1e-9 t_s (a billionth of a contact's period adds nothing), got " << s.dt;
    return why.str();
  }
  if (!(s.skin >= 0.0) || !std::isfinite(s.skin)) return "skin must be a number ≥ 0";
  if (s.grains.empty()) return "the scene has no grains";
  for (std::size_t i = 0; i < s.grains.size(); ++i) {
    const GrainDef& g = s.grains[i];
    if (g.shape.size() < 3) {
      why << "grain " << i << " has no valid shape";
      return why.str();
    }
    if (!finite(g.position) || !finite(g.velocity) || !std::isfinite(g.angle) || !std::isfinite(g.omega)) {
      why << "grain " << i << " has a non-finite initial state";
      return why.str();
    }
  }
  if (s.gravity && !finite(*s.gravity)) return "gravity must be finite";
  if (s.friction) {
    if (!(s.friction->mu >= 0.0) || !std::isfinite(s.friction->mu)) return "friction mu must be ≥ 0";
    if (!(s.friction->kt > 0.0) || !std::isfinite(s.friction->kt)) return "friction kt must be > 0";
  }
  if (s.viscosity && (!(s.viscosity->nu >= 0.0) || !std::isfinite(s.viscosity->nu)))
    return "viscosity nu must be ≥ 0";
  for (int w = 0; w < kWallCount; ++w) {
    if (!s.walls[w]) continue;
    const WallDef& d = *s.walls[w];
    const char* name = to_string(static_cast<WallSide>(w));
    if (!std::isfinite(d.position) || !std::isfinite(d.velocity) || !std::isfinite(d.stress)) {
      why << name << " wall: non-finite value";
      return why.str();
    }
    if (!(d.friction >= 0.0) || !std::isfinite(d.friction)) {
      why << name << " wall: friction must be ≥ 0";
      return why.str();
    }
    if (d.friction > 0.0 && !s.friction) {
      why << name << " wall: wall friction needs [effects.friction] (its kt is used)";
      return why.str();
    }
    if (d.mode == WallMode::kStress) {
      if (!(d.mass > 0.0) || !std::isfinite(d.mass)) {
        why << name << " wall: mass must be > 0";
        return why.str();
      }
      // σ·L needs the wall's length: the distance between the two walls across it.
      const bool horizontal = w <= static_cast<int>(WallSide::kTop);
      const int a = horizontal ? 2 : 0, b = horizontal ? 3 : 1;
      if (!s.walls[a] || !s.walls[b]) {
        why << name << " wall: a stress-controlled wall needs both walls across it ("
            << to_string(static_cast<WallSide>(a)) << " and " << to_string(static_cast<WallSide>(b))
            << ") to define its length";
        return why.str();
      }
    }
  }
  const auto& w = s.walls;
  if (w[0] && w[1] && !(w[1]->position > w[0]->position)) {
    std::ostringstream why;
    why << "top wall must be above the bottom wall (top at y = " << w[1]->position
        << ", bottom at y = " << w[0]->position << ")";
    return why.str();
  }
  if (w[2] && w[3] && !(w[3]->position > w[2]->position)) {
    std::ostringstream why;
    why << "right wall must be right of the left wall (right at x = " << w[3]->position
        << ", left at x = " << w[2]->position << ")";
    return why.str();
  }
  if (!(s.health.max_overlap_fraction > 0.0) || !(s.health.max_kinetic_energy > 0.0) ||
      s.health.check_every < 1)
    return "health limits must be positive";
  return {};
}

namespace {
// FNV-1a over the bytes of each value, in a fixed order.
struct Hasher {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void f(double v) { bytes(&v, sizeof v); }
  void i(std::int64_t v) { bytes(&v, sizeof v); }
  void v(const Vec2& x) { f(x.x()), f(x.y()); }
};
}  // namespace

std::uint64_t scene_hash(const SceneDef& s) {
  Hasher h;
  h.f(s.density), h.f(s.kn), h.i(static_cast<std::int64_t>(s.grains.size()));
  for (const GrainDef& g : s.grains) {
    h.i(g.shape.size());
    for (const Vec2& p : g.shape.vertices()) h.v(p);
    h.v(g.position), h.f(g.angle), h.v(g.velocity), h.f(g.omega);
  }
  for (const auto& w : s.walls) {
    h.i(w ? 1 : 0);
    if (w)
      h.i(static_cast<int>(w->mode)), h.f(w->position), h.f(w->velocity), h.f(w->stress), h.f(w->mass),
          h.f(w->friction);
  }
  h.i(s.gravity ? 1 : 0);
  if (s.gravity) h.v(*s.gravity);
  h.i(s.friction ? 1 : 0);
  if (s.friction) h.f(s.friction->mu), h.f(s.friction->kt);
  h.i(s.viscosity ? 1 : 0);
  if (s.viscosity) h.f(s.viscosity->nu);
  h.i(static_cast<int>(s.integrator)), h.f(s.dt);
  // The skin is left out on purpose: results do not depend on it.
  return h.h;
}

}  // namespace ratchet
