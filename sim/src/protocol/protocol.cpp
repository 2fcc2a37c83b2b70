// The experiment's stages driving a World (sim/protocol/protocol.h, MODEL.md: Protocol).
#include "ratchet/sim/protocol/protocol.h"

#include <cmath>
#include <cstring>
#include <numbers>
#include <set>
#include <sstream>

#include "ratchet/sim/world/world.h"

namespace ratchet {

const char* to_string(StageKind kind) {
  switch (kind) {
    case StageKind::kSettle:
      return "settle";
    case StageKind::kCompress:
      return "compress";
    case StageKind::kCycle:
      return "cycle";
  }
  return "?";
}

namespace {
bool is_horizontal(int k) {
  return k <= static_cast<int>(WallSide::kTop);
}  // bottom, top: σ1

std::string g6(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}
}  // namespace

Result<Protocol> Protocol::create(const ProtocolDef& def, const SceneDef& scene) {
  using R = Result<Protocol>;
  if (!(def.p0 > 0.0) || !std::isfinite(def.p0)) return R::failure("protocol: p0 must be > 0 (unit: k_n)");
  if (def.stages.empty()) return R::failure("protocol: no stages");
  Protocol p;
  p.def_ = def;
  p.dt_ = scene.dt;
  p.gravity_ = scene.gravity;
  bool any_vertical = false, any_horizontal = false;
  for (int k = 0; k < kWallCount; ++k) {
    p.stress_wall_[k] = scene.walls[k] && scene.walls[k]->mode == WallMode::kStress;
    (is_horizontal(k) ? any_horizontal : any_vertical) |= p.stress_wall_[k];
  }
  std::set<std::string> names;
  for (const StageDef& st : def.stages) {
    const std::string where = "protocol stage '" + st.name + "': ";
    if (st.name.empty()) return R::failure("protocol: every stage needs a name");
    if (!names.insert(st.name).second) return R::failure(where + "two stages have this name");
    if (st.gravity && !scene.gravity)
      return R::failure(where + "gravity = true, but the scene has no [effects] gravity");
    if (!any_horizontal || !any_vertical)
      return R::failure(
          where +
          "the loads need a stress-controlled wall on a horizontal side (σ1) and on a vertical side (σ2)");
    if (!(st.rest_ke > 0.0) || !(st.hold >= 0.0) || !(st.max_duration > 0.0) || st.check_every < 1)
      return R::failure(where + "rest_ke and max_duration must be > 0, hold ≥ 0, check_every ≥ 1");
    if (!(st.stress_tolerance > 0.0)) return R::failure(where + "stress_tolerance must be > 0");
    if (st.kind == StageKind::kCycle) {
      if (st.cycles < 1) return R::failure(where + "cycles must be ≥ 1");
      if (!(st.t0 > 0.0) || !std::isfinite(st.t0)) return R::failure(where + "t0 must be > 0 (unit: t_s)");
      if (!(st.amplitude >= 0.0) || !std::isfinite(st.amplitude) || !std::isfinite(st.phase))
        return R::failure(where + "amplitude (Δσ/p0) must be ≥ 0 and phase finite");
      const double steps = 2.0 * st.t0 / scene.dt;
      if (std::abs(steps - std::round(steps)) > 1e-9 * steps)
        return R::failure(where + "a cycle (2 t0 = " + g6(2.0 * st.t0) +
                          " t_s) must be a whole number of steps of dt = " + g6(scene.dt) + " t_s");
    }
  }
  return p;
}

int Protocol::find_stage(const std::string& name) const {
  for (std::size_t s = 0; s < def_.stages.size(); ++s)
    if (def_.stages[s].name == name) return static_cast<int>(s);
  return -1;
}

std::int64_t Protocol::stage_steps(const World& world) const {
  return world.step_count() - state_.stage_start_step;
}
double Protocol::stage_time(const World& world) const {
  return static_cast<double>(stage_steps(world)) * dt_;
}

std::int64_t Protocol::steps_per_cycle() const {
  if (done() || stage().kind != StageKind::kCycle) return 0;
  return std::llround(2.0 * stage().t0 / dt_);
}

int Protocol::cycle(const World& world) const {
  const std::int64_t spc = steps_per_cycle();
  if (spc <= 0) return -1;
  return static_cast<int>(stage_steps(world) / spc);
}

double Protocol::sigma1_at(double t) const {
  return sigma1_in(state_.stage, t);
}

double Protocol::sigma1_in(int stage, double t) const {
  if (stage < 0 || stage >= static_cast<int>(def_.stages.size())) return def_.p0;
  const StageDef& st = def_.stages[static_cast<std::size_t>(stage)];
  if (st.kind != StageKind::kCycle) return def_.p0;
  const double dsigma = st.amplitude * def_.p0;
  return def_.p0 +
         0.5 * std::numbers::sqrt2 * dsigma * (1.0 - std::cos(std::numbers::pi * t / st.t0 + st.phase));
}

double Protocol::sigma2_at(double) const {
  return def_.p0;
}

void Protocol::prepare(World& world) const {
  if (done()) return;
  const StageDef& st = stage();
  const double t = stage_time(world) + dt_;  // the step's forces are evaluated at t + dt
  const double s1 = sigma1_at(t), s2 = sigma2_at(t);
  for (int k = 0; k < kWallCount; ++k)
    if (stress_wall_[k]) world.set_wall_stress(static_cast<WallSide>(k), is_horizontal(k) ? s1 : s2);
  const bool want = st.gravity;
  if (want != world.gravity().has_value()) world.set_gravity(want ? gravity_ : std::nullopt);
}

double Protocol::wall_stress(const World& world, WallSide side) {
  const int k = static_cast<int>(side);
  if (!world.has_wall(side)) return 0.0;
  const bool horizontal = is_horizontal(k);
  const WallSide a = horizontal ? WallSide::kLeft : WallSide::kBottom,
                 b = horizontal ? WallSide::kRight : WallSide::kTop;
  if (!world.has_wall(a) || !world.has_wall(b)) return 0.0;
  const double length = world.wall(b).position - world.wall(a).position;
  return world.wall(side).contact_force / length;
}

double Protocol::ke_per_grain(const World& world) {
  return world.grain_count() > 0 ? world.kinetic_energy() / world.grain_count() : 0.0;
}

bool Protocol::rest_met(const World& world, std::string* why) const {
  const StageDef& st = stage();
  const double ke = ke_per_grain(world);
  bool ok = ke < st.rest_ke;
  std::ostringstream s;
  s << "mean kinetic energy per grain " << g6(ke) << " k_n l^2 (limit " << g6(st.rest_ke) << ")";
  if (st.kind == StageKind::kCompress) {
    s << ", wall stresses";
    for (int k = 0; k < kWallCount; ++k) {
      const auto side = static_cast<WallSide>(k);
      if (!world.has_wall(side)) continue;
      const double sigma = wall_stress(world, side);
      ok = ok && std::abs(sigma - def_.p0) <= st.stress_tolerance * def_.p0;
      s << ' ' << to_string(side) << ' ' << g6(sigma / def_.p0) << " p0";
    }
    s << " (tolerance " << g6(st.stress_tolerance) << " p0)";
  }
  if (why) *why = s.str();
  return ok;
}

ProtocolEvents Protocol::after_step(const World& world) {
  ProtocolEvents ev;
  if (done()) return ev;
  const StageDef& st = stage();
  const std::int64_t steps = stage_steps(world);
  const std::int64_t now = world.step_count();
  bool finished = false;
  if (st.kind == StageKind::kCycle) {
    const std::int64_t spc = steps_per_cycle();
    if (steps > 0 && steps % spc == 0) {
      ev.cycle_end = true;
      ev.cycles_done = static_cast<int>(steps / spc);
      finished = ev.cycles_done >= st.cycles;
    }
  } else if (steps % st.check_every == 0) {
    if (rest_met(world, nullptr)) {
      if (state_.rest_since_step < 0) state_.rest_since_step = now;
      finished = static_cast<double>(now - state_.rest_since_step) * dt_ >= st.hold;
    } else {
      state_.rest_since_step = -1;
    }
    if (!finished && static_cast<double>(steps) * dt_ >= st.max_duration) {
      std::string why;
      rest_met(world, &why);
      failure_ = "stage '" + st.name + "' (" + to_string(st.kind) + ") did not come to rest within " +
                 g6(st.max_duration) + " t_s: " + why +
                 "; raise max_duration, loosen the criterion, or check the damping (viscosity)";
      ev.failed = true;
      return ev;
    }
  }
  if (finished) {
    ev.stage_done = true;
    ev.completed_stage = state_.stage;
    ++state_.stage;
    state_.stage_start_step = now;
    state_.rest_since_step = -1;
  }
  return ev;
}

std::vector<std::uint8_t> save_protocol_state(const ProtocolState& s) {
  std::vector<std::uint8_t> out(4 + 8 + 8);
  std::memcpy(out.data(), &s.stage, 4);
  std::memcpy(out.data() + 4, &s.stage_start_step, 8);
  std::memcpy(out.data() + 12, &s.rest_since_step, 8);
  return out;
}

Result<ProtocolState> load_protocol_state(std::span<const std::uint8_t> bytes) {
  if (bytes.size() != 20) return Result<ProtocolState>::failure("protocol state has the wrong size");
  ProtocolState s;
  std::memcpy(&s.stage, bytes.data(), 4);
  std::memcpy(&s.stage_start_step, bytes.data() + 4, 8);
  std::memcpy(&s.rest_since_step, bytes.data() + 12, 8);
  return s;
}

}  // namespace ratchet
