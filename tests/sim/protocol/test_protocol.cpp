// The protocol (sim/protocol): the loading formula, cycle ends at the unloaded state, the
// compression stage's criterion, a failing stage, and bad definitions.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "ratchet/sim/protocol/protocol.h"
#include "support/scenes.h"
#include "support/world.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {
StageDef stage(const char* name, StageKind kind) {
  StageDef s;
  s.name = name;
  s.kind = kind;
  return s;
}
}  // namespace

TEST_CASE("protocol: σ1 follows the loading formula and cycles end at the unloaded state", "[protocol]") {
  SceneDef s = voronoi_box(4, 4, 1, 0.0);
  s.gravity.reset();
  s.dt = 0.1;
  ProtocolDef def;
  def.p0 = 1e-3;
  StageDef c = stage("cycle", StageKind::kCycle);
  c.cycles = 2, c.t0 = 20.0, c.amplitude = 0.6;
  def.stages = {c};
  Protocol p = Protocol::create(def, s).value();
  World w = make_world(s);
  REQUIRE(p.steps_per_cycle() == 400);
  CHECK(p.sigma1_at(20.0) == Approx(1e-3 + std::numbers::sqrt2 * 0.6e-3));  // peak: p0 + √2 Δσ at t0
  std::vector<std::int64_t> ends;
  double max_dev = 0.0;
  while (!p.done()) {
    p.prepare(w);
    // The stress the step is evaluated with is the formula at the step's end time.
    const double t = p.stage_time(w) + s.dt;
    const double expected =
        1e-3 + 0.5 * std::numbers::sqrt2 * 0.6e-3 * (1.0 - std::cos(std::numbers::pi * t / 20.0));
    max_dev = std::max(max_dev, std::abs(w.wall(WallSide::kTop).stress - expected));
    CHECK(w.wall(WallSide::kRight).stress == 1e-3);  // σ2 = p0
    REQUIRE(w.step());
    const ProtocolEvents ev = p.after_step(w);
    if (ev.cycle_end) {
      ends.push_back(w.step_count());
      CHECK(p.sigma1_at(static_cast<double>(ev.cycles_done) * 40.0) == Approx(1e-3).epsilon(1e-12));
    }
  }
  CHECK(max_dev < 1e-15);
  CHECK(ends == std::vector<std::int64_t>{400, 800});
}

TEST_CASE("protocol: compression stops at rest with every wall within its tolerance of p0", "[protocol]") {
  SceneDef s = voronoi_box(6, 6, 4, 0.05);
  s.gravity = Vec2(0.0, -2e-5);
  ProtocolDef def;
  def.p0 = 1e-3;
  StageDef settle = stage("settle", StageKind::kSettle);
  settle.gravity = true, settle.rest_ke = 1e-9, settle.hold = 20.0, settle.max_duration = 20000.0;
  StageDef compress = stage("compress", StageKind::kCompress);
  compress.rest_ke = 1e-10, compress.stress_tolerance = 0.01, compress.hold = 20.0,
  compress.max_duration = 20000.0;
  def.stages = {settle, compress};
  Protocol p = Protocol::create(def, s).value();
  World w = make_world(s);
  std::vector<int> done;
  while (!p.done()) {
    p.prepare(w);
    REQUIRE(w.step());
    const ProtocolEvents ev = p.after_step(w);
    REQUIRE_FALSE(ev.failed);
    if (ev.stage_done) done.push_back(ev.completed_stage);
    if (ev.stage_done && ev.completed_stage == 0) CHECK(w.gravity().has_value());  // settled with gravity
  }
  CHECK(done == std::vector<int>{0, 1});
  for (int k = 0; k < kWallCount; ++k) {
    INFO(to_string(static_cast<WallSide>(k)));
    CHECK(Protocol::wall_stress(w, static_cast<WallSide>(k)) == Approx(1e-3).epsilon(0.01));
  }
  CHECK(Protocol::ke_per_grain(w) < 1e-10);
  p.prepare(w);                          // after the last stage nothing changes
  CHECK_FALSE(w.gravity().has_value());  // gravity was switched off for the compression
}

TEST_CASE("protocol: a stage that cannot meet its criterion fails with the values", "[protocol]") {
  SceneDef s = voronoi_box(4, 4, 1, 0.05);
  ProtocolDef def;
  StageDef settle = stage("settle", StageKind::kSettle);
  settle.gravity = true, settle.rest_ke = 1e-30, settle.max_duration = 10.0;
  def.stages = {settle};
  Protocol p = Protocol::create(def, s).value();
  World w = make_world(s);
  ProtocolEvents ev;
  for (int k = 0; k < 1000 && !ev.failed; ++k) {
    p.prepare(w);
    REQUIRE(w.step());
    ev = p.after_step(w);
  }
  REQUIRE(ev.failed);
  CHECK(w.time() == Approx(10.0));
  CHECK(p.failure().find("stage 'settle' (settle) did not come to rest within 10 t_s") == 0);
  CHECK(p.failure().find("limit 1e-30") != std::string::npos);
}

TEST_CASE("protocol: bad definitions are refused with one line", "[protocol]") {
  SceneDef s = voronoi_box(4, 4, 1, 0.0);
  const auto error = [&](ProtocolDef d) {
    const Result<Protocol> p = Protocol::create(d, s);
    return p.ok() ? std::string("ok") : p.error();
  };
  ProtocolDef d;
  d.stages = {stage("a", StageKind::kSettle), stage("a", StageKind::kCompress)};
  CHECK(error(d) == "protocol stage 'a': two stages have this name");
  StageDef c = stage("c", StageKind::kCycle);
  c.cycles = 1, c.t0 = 1.025;  // 2 t0 / dt = 41 steps: fine
  d.stages = {c};
  CHECK(error(d) == "ok");
  d.stages[0].t0 = 1.0125;  // 40.5 steps
  CHECK(error(d).find("must be a whole number of steps") != std::string::npos);
  d.stages[0].t0 = 2.0, d.stages[0].cycles = 0;
  CHECK(error(d) == "protocol stage 'c': cycles must be ≥ 1");
  d.p0 = -1.0;
  CHECK(error(d) == "protocol: p0 must be > 0 (unit: k_n)");
  SceneDef fixed = s;
  wall(fixed, WallSide::kTop) = fixed_wall(5.0);
  d.p0 = 1e-3, d.stages = {stage("s", StageKind::kSettle)};
  const Result<Protocol> p = Protocol::create(d, fixed);
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().find("stress-controlled wall on a horizontal side") != std::string::npos);
}

TEST_CASE("protocol: its state survives a round trip through bytes", "[protocol]") {
  const ProtocolState s{2, 123456789012LL, -1};
  const auto bytes = save_protocol_state(s);
  const ProtocolState r = load_protocol_state(bytes).value();
  CHECK(r.stage == 2);
  CHECK(r.stage_start_step == 123456789012LL);
  CHECK(r.rest_since_step == -1);
  CHECK_FALSE(load_protocol_state(std::span(bytes).first(10)).ok());
}
