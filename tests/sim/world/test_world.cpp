// The engine's promises beyond physics: results independent of threads and of the neighbour-list
// skin (bitwise), checkpoints that resume bitwise and refuse what they cannot resume, effects that
// are absent when the scene does not name them, and numerical failures that stop with a reason.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <tuple>

#include "ratchet/sim/world/world.h"
#include "support/scenes.h"
#include "support/world.h"

using namespace ratchet;
using namespace ratchet::testing;

namespace {
std::uint64_t run_hash(SceneDef s, int threads, std::int64_t steps, double skin) {
  s.skin = skin;
  World w = make_world(s);
  w.set_threads(threads);
  REQUIRE(w.advance(steps));
  REQUIRE(w.contact_count() > 20);  // a packing, not a gas
  return w.state_hash();
}
}  // namespace

TEST_CASE("determinism: the same scene gives bitwise the same state with 1 and 2 threads",
          "[world][determinism]") {
  const SceneDef s = voronoi_box(8, 8, 3);
  const auto h1 = run_hash(s, 1, 1500, 0.1);
  CHECK(run_hash(s, 2, 1500, 0.1) == h1);
  // More blocks than cores: the force loops' split into a block a thread, and the moves of its
  // boundaries towards equal work, change no result either.
  CHECK(run_hash(s, 3, 1500, 0.1) == h1);
  CHECK(run_hash(s, 5, 1500, 0.1) == h1);
  CHECK(run_hash(s, 1, 1500, 0.1) == h1);  // and run to run
  SceneDef other = s;
  other.grains[5].velocity.x() += 1e-12;  // the hash does see a change
  CHECK(run_hash(other, 1, 1500, 0.1) != h1);
}

TEST_CASE("advance: work between steps sees and changes the world as between step() calls",
          "[world][determinism]") {
  // advance(n, after_each) keeps its team of threads across the steps and runs after_each on the
  // calling thread between two of them. Here it changes the top wall's load at every 50th step and
  // records the state's hash at every 64th (one after a health check, with its last good copy):
  // with 1, 2 and 3 threads the record and the final state must be those of a step() loop.
  const SceneDef s = voronoi_box(6, 6, 9);
  const auto every = static_cast<std::int64_t>(s.health.check_every);
  REQUIRE(64 % every == 0);
  struct Record {
    std::vector<std::uint64_t> hashes;
    std::vector<std::uint8_t> last_good, state, final_last_good;
    std::int64_t steps = 0;
  };
  auto between = [](World& w, Record& r) {
    if (w.step_count() % 50 == 0)
      w.set_wall_stress(WallSide::kTop, 1e-3 * (1.0 + 0.1 * (w.step_count() / 50 % 3)));
    if (w.step_count() % 64 == 0) {
      r.hashes.push_back(w.state_hash());
      r.last_good = w.save_last_good_state();  // the check of this very step
    }
    return w.step_count() < 700;  // stops the advance there
  };
  Record one;
  {
    World w = make_world(s);
    while (w.step()) {
      if (!between(w, one)) break;
    }
    one.state = w.save_state(), one.steps = w.step_count(), one.final_last_good = w.save_last_good_state();
  }
  REQUIRE(one.steps == 700);
  REQUIRE(one.hashes.size() == 10);
  for (int threads : {1, 2, 3}) {
    World w = make_world(s);
    w.set_threads(threads);
    Record r;
    REQUIRE(w.advance(1000, [&] { return between(w, r); }));
    CHECK(w.step_count() == one.steps);
    CHECK(r.hashes == one.hashes);
    CHECK(r.last_good == one.last_good);
    CHECK(w.save_state() == one.state);
    CHECK(w.save_last_good_state() == one.final_last_good);  // step 688's check
  }
}

TEST_CASE("advance: an exception between steps leaves advance() after the step it followed",
          "[world][determinism]") {
  const SceneDef s = voronoi_box(5, 5, 10);
  World at_128 = make_world(s);
  REQUIRE(at_128.advance(128));  // a check step: its last good state is its own
  World plain = make_world(s);
  REQUIRE(plain.advance(300));
  for (int threads : {1, 2}) {
    World w = make_world(s);
    w.set_threads(threads);
    CHECK_THROWS_AS(w.advance(300,
                              [&] {
                                if (w.step_count() == 128) throw std::runtime_error("between steps");
                                return true;
                              }),
                    std::runtime_error);
    CHECK(w.step_count() == 128);
    CHECK(w.save_state() == at_128.save_state());
    CHECK(w.save_last_good_state() == at_128.save_last_good_state());
    REQUIRE(w.advance(300 - 128));  // and it goes on as if nothing had happened
    CHECK(w.save_state() == plain.save_state());
  }
}

TEST_CASE("neighbours: results do not depend on the skin (bitwise)", "[world][neighbours]") {
  const SceneDef s = voronoi_box(8, 8, 4);
  const auto h = run_hash(s, 1, 1500, 0.1);
  CHECK(run_hash(s, 1, 1500, 0.0) == h);  // rebuilt every step
  CHECK(run_hash(s, 1, 1500, 0.02) == h);
  CHECK(run_hash(s, 2, 1500, 0.5) == h);
}

TEST_CASE("apart pairs: skipping the pairs proven apart changes no result (bitwise)", "[world][apart]") {
  // A packing that closes up from gaps of 2 %, and the same with every grain thrown about (moving
  // and spinning fast, so that the odometers' rotation term matters): the contact loop skips pairs
  // it has proven apart until their grains have moved that far. Turned off (RATCHET_APART=off)
  // every pair is clipped at every step; the states must be bitwise the same.
  SceneDef calm = voronoi_box(8, 8, 6);
  SceneDef wild = calm;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (GrainDef& g : wild.grains) g.velocity = Vec2(0.02 * u(rng), 0.02 * u(rng)), g.omega = 0.05 * u(rng);
  for (const SceneDef* s : {&calm, &wild}) {
    auto run = [&](const char* mode, int threads, std::int64_t& skipped) {
      ::setenv("RATCHET_APART", mode, 1);
      World w = make_world(*s);
      ::unsetenv("RATCHET_APART");
      w.set_threads(threads);
      REQUIRE(w.advance(1500));
      REQUIRE(w.contact_count() > 20);
      skipped = w.profile().pairs_apart;
      return w.state_hash();
    };
    std::int64_t on = 0, on2 = 0, off = 0;
    const auto h = run("auto", 1, on);
    CHECK(run("off", 1, off) == h);
    CHECK(run("auto", 2, on2) == h);
    CHECK(off == 0);
    CHECK(on > 0);  // it did skip, so the comparison says something
    CHECK(on2 == on);
  }
}

TEST_CASE("apart from the walls: skipping grains proven clear of every wall changes no result",
          "[world][apart]") {
  // Grains that start far from the walls and reach them: some thrown at the fixed walls, some
  // waited for by walls that move in (one at a set velocity, one pushed by its stress). The skip
  // must end before each first touch, or the states would differ from RATCHET_APART=off.
  SceneDef s;
  s.friction = FrictionDef{};
  s.viscosity = ViscosityDef{};
  s.dt = 0.05;
  s.skin = 4.0;  // rebuilds (which start every bound afresh) rare: the bounds must hold for long
  const ConvexPolygon square = rectangle(0.8, 0.8);
  s.grains.push_back(grain(square, Vec2(5.0, 5.0), Vec2(-0.03, 0.0)));              // to the left wall
  s.grains.push_back(grain(square, Vec2(4.0, 4.0), Vec2(0.0, -0.025), 0.3, 0.02));  // to the bottom
  s.grains.push_back(grain(square, Vec2(6.0, 6.0)));  // waits for the top and right walls
  s.grains.push_back(grain(square, Vec2(3.0, 6.5), Vec2(0.0, 0.0), 0.0, 0.05));  // spins, waits
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  wall(s, WallSide::kLeft) = fixed_wall(0.0, 0.3);
  WallDef top = fixed_wall(9.0);
  top.mode = WallMode::kVelocity;
  top.velocity = -0.02;
  wall(s, WallSide::kTop) = top;
  wall(s, WallSide::kRight) = stress_wall(9.0, 2e-3, 5.0);
  auto run = [&](const char* mode, std::int64_t& contacts) {
    ::setenv("RATCHET_APART", mode, 1);
    World w = make_world(s);
    ::unsetenv("RATCHET_APART");
    const bool ok = w.advance(4000);
    INFO(mode << ": " << (ok ? std::string("ok") : w.failure()->message));
    REQUIRE(ok);
    contacts = w.profile().wall_contacts;  // grain–wall contacts updated, summed over the steps
    return w.state_hash();
  };
  std::int64_t on = 0, off = 0;
  const auto h = run("auto", on);
  CHECK(run("off", off) == h);
  CHECK(on == off);
  CHECK(on > 0);  // the walls were reached, so the comparison says something
}

TEST_CASE("neighbours: the list is rebuilt when grains have moved by the skin", "[world][neighbours]") {
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.0), Vec2(0.1, 0.0)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(3.0, 0.0)));
  s.skin = 0.2;
  s.dt = 0.1;
  World w = make_world(s);
  REQUIRE(w.advance(30));  // moved 0.3: at least one rebuild after 0.2
  CHECK(w.profile().rebuilds >= 1);
  CHECK(w.profile().rebuilds <= 2);
  REQUIRE(w.advance(200));  // the grains collide: the pair must have been found
  CHECK(w.velocity(1).x() > 0.05);
}

TEST_CASE("profile: thread 0's barrier waits apart from the phases, none on one thread", "[world][threads]") {
  // StepProfile::waits is thread 0's time at the step's two barriers: no clock on one thread (so
  // exactly 0), and some time on two (each wait is at least a clock read); total() counts it.
  SceneDef s;
  for (int k = 0; k < 16; ++k)
    s.grains.push_back(grain(rectangle(0.9, 0.9), Vec2(1.0 * (k % 4), 1.0 * (k / 4)), Vec2(0.01, 0.0)));
  s.dt = 0.01;
  for (int threads : {1, 2}) {
    World w = make_world(s);
    w.set_threads(threads);
    REQUIRE(w.advance(50));
    const StepProfile& p = w.profile();
    INFO(threads << " threads: waits " << p.waits << " s");
    if (threads == 1)
      CHECK(p.waits == 0.0);
    else
      CHECK(p.waits > 0.0);
    CHECK(p.total() == p.predict + p.neighbours + p.contacts + p.walls + p.integrate + p.waits);
  }
}

TEST_CASE("checkpoint: resuming gives bitwise the same trajectory", "[world][checkpoint]") {
  for (IntegratorKind integrator : {IntegratorKind::kGear5, IntegratorKind::kVerlet}) {
    SceneDef s = voronoi_box(6, 6, 8);
    s.integrator = integrator;
    World a = make_world(s);
    REQUIRE(a.advance(1200));
    const std::uint64_t expected = a.state_hash();

    World b = make_world(s);
    REQUIRE(b.advance(700));
    const std::vector<std::uint8_t> bytes = b.save_state();
    World c = make_world(s);  // a new process, as it were
    const Result<bool> r = c.restore_state(bytes);
    INFO(r.error());
    REQUIRE(r.ok());
    CHECK(c.step_count() == 700);
    CHECK(c.state_hash() == b.state_hash());
    REQUIRE(c.advance(500));
    CHECK(c.state_hash() == expected);
  }
}

TEST_CASE("checkpoint: truncated, corrupt, other-scene and other-version data are refused",
          "[world][checkpoint]") {
  const SceneDef s = voronoi_box(4, 4, 2);
  World w = make_world(s);
  REQUIRE(w.advance(100));
  const std::vector<std::uint8_t> good = w.save_state();
  World target = make_world(s);
  const std::uint64_t before = target.state_hash();

  std::vector<std::uint8_t> truncated(good.begin(), good.begin() + static_cast<long>(good.size() / 2));
  Result<bool> r = target.restore_state(truncated);
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::Contains("truncated") || Catch::Contains("corrupt"));

  std::vector<std::uint8_t> corrupt = good;
  corrupt[good.size() / 2] ^= 0x40;
  r = target.restore_state(corrupt);
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::Contains("corrupt"));

  std::vector<std::uint8_t> other_version = good;
  other_version[8] = 99;  // format field
  r = target.restore_state(other_version);
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::Contains("format 99"));

  // Another version: its version field changed and the checksum (FNV-1a 64 of all but the last 8
  // bytes) sealed again. Changed without the seal, it is damage, not another version; a version
  // field that is not text is not printed.
  const auto seal = [](std::vector<std::uint8_t> b) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t k = 0; k + 8 < b.size(); ++k) h = (h ^ b[k]) * 1099511628211ull;
    std::memcpy(b.data() + b.size() - 8, &h, 8);
    return b;
  };
  std::uint32_t vlen = 0;
  std::memcpy(&vlen, good.data() + 12, 4);
  REQUIRE(vlen >= 1);
  std::vector<std::uint8_t> newer = good;
  newer[16 + vlen - 1] = 'X';
  r = target.restore_state(newer);
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::Contains("corrupt (checksum)"));
  r = target.restore_state(seal(newer));
  CHECK(!r.ok());
  CHECK_THAT(r.error(),
             Catch::StartsWith("checkpoint written by ratchet " +
                               std::string(good.begin() + 16, good.begin() + 15 + vlen) + "X, this is"));
  newer[16] = '\n';
  r = target.restore_state(seal(newer));
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::StartsWith("checkpoint written by ratchet (unreadable), this is"));

  SceneDef other = s;
  other.friction->mu = 0.3;
  World w2 = make_world(other);
  r = w2.restore_state(good);
  CHECK(!r.ok());
  CHECK_THAT(r.error(), Catch::Contains("another scene"));

  r = target.restore_state(std::vector<std::uint8_t>{'x', 'y'});
  CHECK(!r.ok());
  CHECK(target.state_hash() == before);  // nothing was half-restored
}

TEST_CASE("effects: a frictionless scene carries no tangential memory, friction allocates it",
          "[world][effects]") {
  SceneDef s = voronoi_box(5, 5, 1);
  s.friction.reset();
  World w = make_world(s);
  REQUIRE(w.advance(200));
  CHECK(!w.has_tangential_memory());
  CHECK(w.tangential_memory_size() == 0);
  w.for_each_contact([](const ContactView& c) {
    CHECK(c.ft == 0.0);
    CHECK(c.xi_total == 0.0);
  });

  SceneDef f = voronoi_box(5, 5, 1);
  World wf = make_world(f);
  REQUIRE(wf.advance(200));
  CHECK(wf.has_tangential_memory());
  CHECK(wf.tangential_memory_size() > 0);
  double max_ft = 0.0;
  wf.for_each_contact([&](const ContactView& c) { max_ft = std::max(max_ft, std::abs(c.ft)); });
  CHECK(max_ft > 0.0);
}

TEST_CASE("health: the likely cause is the scene before any step, and not the time step when it is small",
          "[world][health]") {
  // A grain placed 40 % into the floor: World::create refuses the initial state, blaming the scene.
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.1)));
  wall(s, WallSide::kBottom) = fixed_wall(0.0);
  const Result<World> made = World::create(s);
  REQUIRE(!made);
  CHECK_THAT(made.error(),
             Catch::StartsWith("initial state: step 0 (t = 0): grain 0 is 40 % into the bottom wall"));
  CHECK_THAT(made.error(),
             Catch::EndsWith("likely cause: the scene's initial state (before any step: the grains' "
                             "positions, velocities and loads as given)"));
  CHECK_THAT(made.error(), !Catch::Contains("time step"));
  // Two grains thrown at each other at a speed the contact cannot stop within 20 % of overlap, at a
  // small time step: the cause named is the speed, with the time step cleared.
  SceneDef t;
  t.dt = 0.01;
  t.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(-0.51, 0.0), Vec2(0.9, 0.0)));
  t.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.51, 0.0), Vec2(-0.9, 0.0)));
  World w = make_world(t);
  bool ok = true;
  for (int k = 0; k < 100 && ok; ++k) ok = w.step();
  REQUIRE(!ok);
  const std::string& m = w.failure()->message;
  INFO(m);
  CHECK_THAT(m, Catch::Contains("grains 0 and 1 overlap by"));
  CHECK_THAT(
      m, Catch::Contains(
             "likely cause: velocities or loads too large for k_n (the time step, dt = 0.01, is within the "
             "recommended dt <= "));
}

TEST_CASE("scene: walls in the wrong order are refused with their positions", "[world][scene]") {
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 5.0)));
  wall(s, WallSide::kBottom) = fixed_wall(2.0);
  wall(s, WallSide::kTop) = fixed_wall(1.0);
  const Result<World> made = World::create(s);
  REQUIRE(!made);
  CHECK_THAT(made.error(),
             Catch::Contains("top wall must be above the bottom wall (top at y = 1, bottom at y = 2)"));
}

TEST_CASE("effects: a wall with friction 0 has no slip or sliding when another wall has friction",
          "[world][effects]") {
  // A square sliding on a frictionless floor (μ = 0), with a rough wall (μ = 0.5) far away: the
  // floor contact takes the frictionless law, so it carries no slip and is never "sliding", as when
  // no wall had friction.
  auto floor_contact = [](double side_mu) {
    SceneDef s;
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5), Vec2(0.01, 0.0)));
    wall(s, WallSide::kBottom) = fixed_wall(0.0, 0.0);
    wall(s, WallSide::kLeft) = fixed_wall(-10.0, side_mu);
    s.gravity = Vec2(0.0, -1e-3);
    s.friction = FrictionDef{0.5, 0.33};
    World w = make_world(s);
    REQUIRE(w.advance(500));
    ContactView floor;
    int found = 0;
    w.for_each_contact([&](const ContactView& c) {
      if (c.wall == static_cast<int>(WallSide::kBottom)) floor = c, ++found;
    });
    REQUIRE(found == 1);
    return floor;
  };
  for (const double side_mu : {0.0, 0.5}) {
    INFO("side wall mu " << side_mu);
    const ContactView c = floor_contact(side_mu);
    CHECK(c.fn > 0.0);
    CHECK(c.xi_total == 0.0);
    CHECK(c.xi_elastic == 0.0);
    CHECK(!c.sliding);
    CHECK(c.ft == 0.0);
  }
}

TEST_CASE("effects: without viscosity nothing damps, an absent gravity pulls nothing", "[world][effects]") {
  // Two squares pressed 1 % into each other, closing or at rest. The contact force (its total,
  // along the normal) is evaluated when the world is made, before any step, at the same overlap in
  // both: without viscosity it does not depend on the grains' velocities at all (bitwise), with ν
  // it grows by the viscous force m* ν v_n = 0.5 · 0.5 · 0.2 = 0.05 (to rounding: 1e-12).
  auto pair_fn = [](double v, bool viscous) {
    SceneDef s;
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(-0.495, 0.0), Vec2(v, 0.0)));
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.495, 0.0), Vec2(-v, 0.0)));
    if (viscous) s.viscosity = ViscosityDef{0.5};
    World w = make_world(s);
    double fn = 0.0;
    int contacts = 0;
    w.for_each_contact([&](const ContactView& c) { fn = c.force.dot(c.normal), ++contacts; });
    REQUIRE(contacts == 1);
    CHECK(w.potential_energy_gravity() == 0.0);
    return fn;
  };
  const double still = pair_fn(0.0, false), closing = pair_fn(0.1, false);
  CHECK(still > 0.0);
  CHECK(closing == still);
  const double damped_still = pair_fn(0.0, true), damped_closing = pair_fn(0.1, true);
  CHECK(damped_still == still);  // at rest the viscous force is 0
  CHECK(damped_closing - still == Approx(0.05).margin(1e-12));
  // A free grain without gravity keeps its velocity and spin exactly.
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 5.0), Vec2(0.01, 0.0), 0.0, 0.001));
  World w = make_world(s);
  REQUIRE(w.advance(1000));
  CHECK(w.velocity(0) == Vec2(0.01, 0.0));
  CHECK(w.omega(0) == 0.001);
}

TEST_CASE("health: the recommended time step is the least of the contact, viscous and wall bounds",
          "[world][health]") {
  // Unit squares (m = 1, I = 1/6, R = 1/sqrt(π)): the face contact k = k_n · 1 / L_c(R, R) with
  // L_c = 2R, the row's top mode ω = sqrt(4 k / m); Gear-5 0.35 / ω, Verlet 1 / ω (step.cpp's
  // bounds, to rounding: 1e-12).
  const double r = 1.0 / std::sqrt(M_PI), omega = std::sqrt(4.0 / (2.0 * r));
  auto advice = [](IntegratorKind kind, std::optional<double> nu, std::optional<double> wall_mass) {
    SceneDef s;
    s.integrator = kind;
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5)));
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(3.0, 0.5)));
    if (nu) s.viscosity = ViscosityDef{*nu};
    if (wall_mass) {
      wall(s, WallSide::kBottom) = fixed_wall(0.0);
      wall(s, WallSide::kLeft) = fixed_wall(-0.5);
      wall(s, WallSide::kRight) = fixed_wall(3.5);
      wall(s, WallSide::kTop) = stress_wall(1.0, 1e-3, *wall_mass);
    }
    return make_world(s).time_step_advice();
  };
  const TimeStepAdvice gear = advice(IntegratorKind::kGear5, std::nullopt, std::nullopt);
  CHECK(gear.dt == Approx(0.35 / omega).epsilon(1e-12));
  CHECK(gear.limit == "the stiffest contact, of grain 0");
  CHECK(advice(IntegratorKind::kVerlet, std::nullopt, std::nullopt).dt == Approx(1.0 / omega).epsilon(1e-12));
  // ν = 0.5 damps a square's rotation at 9 ν (measured): Gear-5 0.1 / 4.5, Verlet 0.4 / 4.5.
  const TimeStepAdvice viscous = advice(IntegratorKind::kGear5, 0.5, std::nullopt);
  CHECK(viscous.dt == Approx(0.1 / 4.5).epsilon(1e-12));
  CHECK(viscous.limit == "viscosity nu = 0.5 on the rotation of grain 0 with Gear-5");
  CHECK(advice(IntegratorKind::kVerlet, 0.5, std::nullopt).dt == Approx(0.4 / 4.5).epsilon(1e-12));
  // A stress wall of mass 1e-4 across a box 4 wide: 4 / (2R) grains along it, each contact
  // k_w = k_n · 1 / (4R): ω² = (4 / 2R) k_w / M.
  const TimeStepAdvice light = advice(IntegratorKind::kGear5, std::nullopt, 1e-4);
  CHECK(light.dt == Approx(0.35 / std::sqrt(4.0 / (2.0 * r) / (4.0 * r) / 1e-4)).epsilon(1e-12));
  CHECK(light.limit == "the top wall's mass, 0.0001");
  CHECK(advice(IntegratorKind::kGear5, std::nullopt, 20.0).dt == gear.dt);  // a heavy wall: the contacts
}

TEST_CASE("health: the grain inside the other is the smaller one, in either order", "[world][health]") {
  for (const bool small_first : {true, false}) {
    SceneDef s;
    const GrainDef big = grain(rectangle(2.0, 2.0), Vec2(0.0, 0.0));
    const GrainDef small = grain(rectangle(0.2, 0.2), Vec2(0.2, 0.1));
    s.grains = small_first ? std::vector<GrainDef>{small, big} : std::vector<GrainDef>{big, small};
    const Result<World> made = World::create(s);
    REQUIRE(!made);
    CHECK_THAT(made.error(),
               Catch::Contains(small_first ? "grain 0 lies inside grain 1" : "grain 1 lies inside grain 0"));
  }
}

TEST_CASE("health: of several contacts too deep, the message names the deepest", "[world][health]") {
  // Unit squares side by side: grains 0 and 1 overlap by 21 % of a grain, 2 and 3 by 30 %.
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.0)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.79, 0.0)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(10.0, 0.0)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(10.7, 0.0)));
  const Result<World> made = World::create(s);
  REQUIRE(!made);
  CHECK_THAT(made.error(), Catch::Contains("of 2 contacts deeper than the limit, the deepest: grains 2 and 3 "
                                           "overlap by 30 % of the smaller grain"));
}

TEST_CASE(
    "health: the kinetic-energy limit is in k_n l^2, and a grain pushed into a fixed floor blames gravity",
    "[world][health]") {
  // k_n = 1000: two free squares at speed 1.5 carry 1.125 per grain in the scene's units, 1.125e-3
  // k_n l^2: far below the limit 0.5. At speed 40, 800 = 0.8 k_n l^2: above it.
  auto ke_run = [](double v) {
    SceneDef s;
    s.kn = 1000.0;
    s.dt = 0.001;
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.0), Vec2(v, 0.0)));
    s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 1e4), Vec2(-v, 0.0)));
    return World::create(s);
  };
  REQUIRE(ke_run(1.5));
  const Result<World> fast = ke_run(40.0);
  REQUIRE(!fast);
  CHECK_THAT(
      fast.error(),
      Catch::Contains("initial state: step 0 (t = 0): kinetic energy 0.8 k_n l^2 per grain (limit 0.5)"));
  // Gravity 10 against a fixed floor: the equilibrium overlap m g L_c / k_n = 22.6 is past the grain.
  SceneDef g;
  g.gravity = Vec2(0.0, -10.0);
  g.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.5)));
  wall(g, WallSide::kBottom) = fixed_wall(0.0);
  World w = make_world(g);
  REQUIRE(!w.advance(1000));
  CHECK_THAT(w.failure()->message, Catch::Contains("% into the bottom wall"));
  CHECK_THAT(w.failure()->message,
             Catch::Contains("likely cause: gravity or the grains' velocities too large"));
}

TEST_CASE("health: a time step far too large stops the run with the step, the grains and the cause",
          "[world][health]") {
  // A loaded packing at dt = 1: ω dt ≈ 1.4 for its stiffest contacts, far outside Gear-5's
  // stability (≈ 0.35); the stress-controlled walls drive the grains into each other.
  SceneDef s = voronoi_box(4, 4, 1);
  s.dt = 1.0;
  World w = make_world(s);
  bool ok = true;
  for (int k = 0; k < 100 && ok; ++k) ok = w.step();
  REQUIRE(!ok);
  REQUIRE(w.failure().has_value());
  const std::string& m = w.failure()->message;
  INFO(m);
  CHECK_THAT(m, Catch::StartsWith("step "));
  CHECK_THAT(m, Catch::Contains("grain"));
  CHECK_THAT(m, Catch::Contains("time step too large"));
  CHECK_THAT(m, Catch::Contains("dt <="));
  // The state is the last one that passed a check: finite, and a later step refuses to run.
  CHECK(std::isfinite(w.position(0).x()));
  CHECK(!w.step());
  CHECK(!w.save_last_good_state().empty());
  CHECK(w.save_last_good_state() == w.save_state());  // the world went back to it
}

TEST_CASE("health: a failure inside advance() is the same failure whatever the thread count",
          "[world][health][determinism]") {
  // advance() keeps one team of threads for all its steps; thread 0 checks the health between them.
  // A failure must stop every thread at the same step, with the same message and the same state
  // restored, as one thread stepping alone.
  SceneDef s = voronoi_box(4, 4, 1);
  s.dt = 1.0;
  auto fail = [&](int threads) {
    World w = make_world(s);
    w.set_threads(threads);
    REQUIRE(!w.advance(100));
    REQUIRE(w.failure().has_value());
    CHECK(!w.advance(10));  // a failed world does not step again
    return std::make_tuple(w.step_count(), w.failure()->message, w.save_state());
  };
  const auto one = fail(1);
  INFO(std::get<1>(one));
  CHECK(std::get<0>(one) < 100);
  for (int threads : {2, 3}) {
    const auto many = fail(threads);
    CHECK(std::get<0>(many) == std::get<0>(one));
    CHECK(std::get<1>(many) == std::get<1>(one));
    CHECK(std::get<2>(many) == std::get<2>(one));
  }
}

TEST_CASE("health: the last good state is the checkpoint of the last passed check, byte for byte",
          "[world][health][checkpoint]") {
  // A check keeps copies of the state; a failure, or a caller, turns them into checkpoint bytes
  // later. They must be the bytes save_state() gave at that check, whatever ran since.
  SceneDef s = voronoi_box(6, 6, 8);
  const auto every = static_cast<std::int64_t>(s.health.check_every);
  World w = make_world(s);
  REQUIRE(w.advance(40 * every - w.step_count()));
  const std::vector<std::uint8_t> at_check = w.save_state();
  REQUIRE(w.contact_count() > 20);
  CHECK(w.save_last_good_state() == at_check);
  REQUIRE(w.advance(every - 1));  // past it, before the next check: still that state
  CHECK(w.save_last_good_state() == at_check);
  CHECK(w.save_state() != at_check);
  REQUIRE(w.advance(1));  // the next check
  CHECK(w.save_last_good_state() == w.save_state());
  // In World::advance's team the threads copy their own grains and pairs at the step after a
  // check: for a check inside one advance() call, the bytes of one thread's copy.
  World one = make_world(s);
  const std::int64_t steps = 41 * every + every / 2 - one.step_count();
  REQUIRE(one.advance(steps));
  for (int threads : {2, 3}) {
    World t = make_world(s);
    t.set_threads(threads);
    REQUIRE(t.advance(steps));
    CHECK(t.save_state() == one.save_state());
    CHECK(t.save_last_good_state() == one.save_last_good_state());
  }
  // A restored world's last good state is the state it was restored to.
  World c = make_world(s);
  REQUIRE(c.restore_state(at_check).ok());
  CHECK(c.save_last_good_state() == at_check);
}

TEST_CASE("health: an invalid scene is refused at creation with one line", "[world][health]") {
  SceneDef s;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.0, 0.0)));
  s.dt = -1.0;
  Result<World> w = World::create(s);
  REQUIRE(!w.ok());
  CHECK(w.error().find('\n') == std::string::npos);
  CHECK_THAT(w.error(), Catch::Contains("dt"));
}

TEST_CASE("ended contacts: a contact with memory that opens is reported once, and only when asked",
          "[world][contact]") {
  // Two squares pressed face to face while sliding past each other (tangential memory), then moving
  // apart: the contact ends once.
  SceneDef s;
  s.friction = FrictionDef{0.5, 0.33};
  s.dt = 0.01;
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(-0.499, 0.0), Vec2(-0.002, 0.01)));
  s.grains.push_back(grain(rectangle(1.0, 1.0), Vec2(0.499, 0.0), Vec2(0.002, -0.01)));
  for (const bool record : {true, false}) {
    World w = make_world(s);
    w.record_ended_contacts(record);
    REQUIRE(w.advance(5));
    REQUIRE(w.take_ended_contacts().empty());  // still in contact
    REQUIRE(w.tangential_memory_size() > 0);
    std::vector<std::uint64_t> ended;
    for (int k = 0; k < 200; ++k) {
      REQUIRE(w.step());
      for (const std::uint64_t key : w.take_ended_contacts()) ended.push_back(key);
    }
    int contacts = 0;
    w.for_each_contact([&](const ContactView&) { ++contacts; });
    CHECK(contacts == 0);  // apart by now
    if (record)
      CHECK(ended == std::vector<std::uint64_t>{std::uint64_t{0} << 32 | 1});  // (i << 32) | j
    else
      CHECK(ended.empty());
  }
}
