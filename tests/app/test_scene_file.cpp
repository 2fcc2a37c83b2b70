// The scene-file loader (app/scene/scene_file.cpp): what a valid file becomes, and the one-line
// "file:line:column: message" of each class of bad input.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "ratchet/sim/geometry/voronoi.h"
#include "scene/scene_file.h"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using ratchet::app::parse_scene;
using ratchet::app::SceneError;
using ratchet::app::SceneFile;

namespace {

/// The message of the SceneError that parsing `text` (as "t.toml") throws, or "(no error)".
std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "t.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

// One unit square and a run: five lines, so what a test appends starts on line 6.
const std::string kBase = R"([[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.0, 0.5]
[run]
steps = 10
)";

}  // namespace

TEST_CASE("a full scene file round-trips into SceneDef", "[app][scene]") {
  const SceneFile f = parse_scene(R"(name = "full"

[model]
density = 2.0
kn = 3

[grains]
allow_overlap = true
[[grains.polygon]]
vertices = [[0, 0], [2, 0], [2, 1], [0, 1]]
position = [1.0, 2.0]
angle = 0.5
velocity = [0.1, -0.2]
omega = 0.3

[walls.bottom]
mode = "fixed"
position = -1.0
friction = 0.4
[walls.top]
mode = "stress"
position = 10.0
stress = 0.002
mass = 5.0
[walls.left]
mode = "velocity"
position = -3.0
velocity = 0.01
[walls.right]
position = 3.0

[effects]
gravity = [0.0, -1e-4]
friction = { mu = 0.3, kt = 0.5 }
[effects.viscosity]
t_r = 4.0

[integrator]
kind = "verlet"
dt = 0.025
skin = 0.2

[run]
duration = 10.0

[output]
states_every = 100
contacts_every = 7

[health]
max_overlap_fraction = 0.3
max_kinetic_energy = 0.25
check_every = 8
)",
                                  "dir/full.toml");
  const ratchet::SceneDef& s = f.scene;
  CHECK(f.path == "dir/full.toml");
  CHECK_THAT(f.text, StartsWith("name = \"full\""));
  CHECK(s.name == "full");
  CHECK(s.density == 2.0);
  CHECK(s.kn == 3.0);  // an integer where a number is expected

  REQUIRE(s.grains.size() == 1);
  const ratchet::GrainDef& g = s.grains[0];
  CHECK(g.shape.area() == Approx(2.0));
  // Re-centred on the centroid (1, 0.5) of the given vertices; `position` is where it goes.
  CHECK(g.shape.vertex(0).x() == Approx(-1.0));
  CHECK(g.shape.vertex(0).y() == Approx(-0.5));
  CHECK(g.position == ratchet::Vec2(1.0, 2.0));
  CHECK(g.angle == 0.5);
  CHECK(g.velocity == ratchet::Vec2(0.1, -0.2));
  CHECK(g.omega == 0.3);

  using ratchet::WallMode;
  using ratchet::WallSide;
  const auto& walls = s.walls;
  REQUIRE(walls[int(WallSide::kBottom)]);
  REQUIRE(walls[int(WallSide::kTop)]);
  REQUIRE(walls[int(WallSide::kLeft)]);
  REQUIRE(walls[int(WallSide::kRight)]);
  CHECK(walls[int(WallSide::kBottom)]->mode == WallMode::kFixed);
  CHECK(walls[int(WallSide::kBottom)]->position == -1.0);
  CHECK(walls[int(WallSide::kBottom)]->friction == 0.4);
  CHECK(walls[int(WallSide::kTop)]->mode == WallMode::kStress);
  CHECK(walls[int(WallSide::kTop)]->position == 10.0);
  CHECK(walls[int(WallSide::kTop)]->stress == 0.002);
  CHECK(walls[int(WallSide::kTop)]->mass == 5.0);
  CHECK(walls[int(WallSide::kLeft)]->mode == WallMode::kVelocity);
  CHECK(walls[int(WallSide::kLeft)]->velocity == 0.01);
  CHECK(walls[int(WallSide::kRight)]->mode == WallMode::kFixed);  // the default mode
  CHECK(walls[int(WallSide::kRight)]->position == 3.0);

  REQUIRE(s.gravity);
  CHECK(*s.gravity == ratchet::Vec2(0.0, -1e-4));
  REQUIRE(s.friction);
  CHECK(s.friction->mu == 0.3);
  CHECK(s.friction->kt == 0.5);
  REQUIRE(s.viscosity);
  CHECK(s.viscosity->nu == 0.25);  // 1 / t_r

  CHECK(s.integrator == ratchet::IntegratorKind::kVerlet);
  CHECK(s.dt == 0.025);
  CHECK(s.skin == 0.2);
  CHECK(f.steps == 400);
  CHECK(f.output.states_every == 100);
  CHECK(f.output.contacts_every == 7);
  CHECK(s.health.max_overlap_fraction == 0.3);
  CHECK(s.health.max_kinetic_energy == 0.25);
  CHECK(s.health.check_every == 8);
}

TEST_CASE("absent optional tables give the defaults, absent effects are not simulated", "[app][scene]") {
  const SceneFile f = parse_scene(kBase, "some/dir/resting.toml");
  const ratchet::SceneDef& s = f.scene;
  const ratchet::SceneDef defaults;
  CHECK(s.name == "resting");  // the file stem
  CHECK(s.density == 1.0);
  CHECK(s.kn == 1.0);
  for (const auto& w : s.walls) CHECK_FALSE(w);
  CHECK_FALSE(s.gravity);
  CHECK_FALSE(s.friction);
  CHECK_FALSE(s.viscosity);
  CHECK(s.integrator == ratchet::IntegratorKind::kGear5);
  CHECK(s.dt == defaults.dt);
  CHECK(s.skin == defaults.skin);
  CHECK(s.health.check_every == defaults.health.check_every);
  CHECK(s.health.max_overlap_fraction == defaults.health.max_overlap_fraction);
  CHECK(f.steps == 10);
  CHECK(f.output.states_every == 0);
  CHECK(f.output.contacts_every == 0);
  const ratchet::GrainDef& g = s.grains.at(0);
  CHECK(g.angle == 0.0);
  CHECK(g.velocity == ratchet::Vec2::Zero());
  CHECK(g.omega == 0.0);

  // An empty effect table turns the effect on with its documented defaults.
  const SceneFile e = parse_scene(kBase + "[effects]\nfriction = {}\n", "t.toml");
  REQUIRE(e.scene.friction);
  CHECK(e.scene.friction->mu == 0.25);
  CHECK(e.scene.friction->kt == 0.33);
}

TEST_CASE("the Voronoi generator gives the paper's sample, spread about its centre", "[app][scene]") {
  const std::string head = "[grains.voronoi]\nnx = 20\nny = 20\nseed = 3\n";
  const std::string run = "[run]\nsteps = 1\n";
  const SceneFile plain = parse_scene(head + run, "t.toml");
  const SceneFile spread = parse_scene(head + "spread = 0.1\norigin = [5, -2]\n" + run, "t.toml");
  REQUIRE(plain.scene.grains.size() == 400);
  REQUIRE(spread.scene.grains.size() == 400);

  const auto sample = ratchet::make_voronoi_sample({20, 20, 1.0, 3});
  REQUIRE(sample.ok());
  double area = 0.0;
  ratchet::Vec2 moment = ratchet::Vec2::Zero();
  double xmin = 1e9, xmax = -1e9;
  for (std::size_t i = 0; i < 400; ++i) {
    const ratchet::GrainDef& p = plain.scene.grains[i];
    const ratchet::GrainDef& q = spread.scene.grains[i];
    CHECK(p.position == sample.value().centroids[i]);
    CHECK(q.shape.vertices() == p.shape.vertices());  // shapes unchanged
    area += q.shape.area();
    moment += q.shape.area() * q.position;
    for (const ratchet::Vec2& v : q.shape.vertices()) {
      xmin = std::min(xmin, q.position.x() + v.x());
      xmax = std::max(xmax, q.position.x() + v.x());
    }
  }
  CHECK(area / 400 == Approx(1.0).epsilon(1e-12));  // mean area ℓ²
  // The area-weighted centre stays where the sample's centre goes: origin + (10, 10).
  CHECK(moment.x() / area == Approx(15.0).epsilon(1e-12));
  CHECK(moment.y() / area == Approx(8.0).epsilon(1e-12));
  // Spread by 10 %: the packing reaches at most 1 ℓ beyond the rectangle on each side, and does.
  CHECK(xmin >= 5.0 - 1.0);
  CHECK(xmin < 5.0 - 0.9);
  CHECK(xmax <= 25.0 + 1.0);
  CHECK(xmax > 25.0 + 0.9);
}

TEST_CASE("copies and step expand one polygon entry into a row of grains", "[app][scene]") {
  const SceneFile f = parse_scene(R"([[grains.polygon]]
vertices = [[0, 0], [1, 0], [1, 1], [0, 1]]
position = [2.0, 0.5]
velocity = [0.0, -0.1]
copies = 3
step = [0.0, 1.0]
[run]
steps = 1
)",
                                  "t.toml");
  REQUIRE(f.scene.grains.size() == 3);
  for (int k = 0; k < 3; ++k) {
    CHECK(f.scene.grains[k].position == ratchet::Vec2(2.0, 0.5 + k));
    CHECK(f.scene.grains[k].velocity == ratchet::Vec2(0.0, -0.1));
  }
  // Squares edge to edge touch, they do not overlap.
  CHECK(f.scene.grains[2].shape.area() == Approx(1.0));
}

TEST_CASE("run.duration becomes whole steps without rounding up a representation error", "[app][scene]") {
  const auto steps = [](const std::string& run) {
    return parse_scene(kBase.substr(0, kBase.find("[run]")) + run, "t.toml").steps;
  };
  CHECK(steps("[integrator]\ndt = 0.1\n[run]\nduration = 1\n") == 10);
  CHECK(steps("[integrator]\ndt = 0.1\n[run]\nduration = 1.1\n") == 11);  // 11.000000000000002
  CHECK(steps("[integrator]\ndt = 0.1\n[run]\nduration = 0.7\n") == 7);   // 6.999999999999999
  CHECK(steps("[integrator]\ndt = 0.1\n[run]\nduration = 1.05\n") == 11);
  CHECK(steps("[integrator]\ndt = 0.05\n[run]\nduration = 2000\n") == 40000);
  CHECK(steps("[run]\nsteps = 7\n") == 7);
}

TEST_CASE("bad input: each class is one line at the right file:line:column", "[app][scene]") {
  SECTION("malformed TOML: toml++'s own position and description") {
    const std::string e = error_of("[run\nsteps = 1\n");
    CHECK_THAT(e, StartsWith("t.toml:1:5: Error while parsing table header"));
    CHECK(e.find('\n') == std::string::npos);
    CHECK_THAT(error_of("a = 1\na = 2\n"), StartsWith("t.toml:2:5: "));
  }
  SECTION("unknown key at the top level, with the allowed keys") {
    const std::string e = error_of("colour = \"red\"\n" + kBase);
    CHECK_THAT(
        e, StartsWith("t.toml:1:1: unknown key \"colour\" in the top level; allowed: \"name\", \"model\""));
  }
  SECTION("unknown key in a table, and a mistyped table name") {
    CHECK_THAT(error_of(kBase + "[integrater]\ndt = 0.1\n"),
               StartsWith("t.toml:6:2: unknown key \"integrater\""));
    CHECK_THAT(error_of(kBase + "[effects]\nfriction = { mu = 0.2, k = 1 }\n"),
               StartsWith("t.toml:7:24: unknown key \"k\" in [effects.friction]"));
  }
  SECTION("a missing required key, at the enclosing table") {
    CHECK(error_of(kBase + "[walls.bottom]\nmode = \"fixed\"\n") ==
          "t.toml:6:1: [walls.bottom]: missing required key \"position\"");
    CHECK(error_of(kBase.substr(0, kBase.find("[run]"))) ==
          "t.toml:1:1: the top level: missing required table [run] (or a [protocol])");
    CHECK_THAT(error_of(kBase + "[walls.top]\nmode = \"stress\"\nposition = 1\n"),
               StartsWith("t.toml:6:1: [walls.top]: missing required key \"stress\" (mode = \"stress\")"));
    // A moving wall without its speed would stand still: no silent default.
    CHECK_THAT(
        error_of(kBase + "[walls.top]\nmode = \"velocity\"\nposition = 1\n"),
        StartsWith("t.toml:6:1: [walls.top]: missing required key \"velocity\" (mode = \"velocity\")"));
  }
  SECTION("a key that only belongs with another mode or kind of grains") {
    CHECK_THAT(
        error_of("[grains]\nallow_overlap = true\n[grains.voronoi]\nnx = 2\nny = 2\n[run]\nsteps = 1\n"),
        StartsWith("t.toml:2:17: grains.allow_overlap: only allowed with [[grains.polygon]]"));
    CHECK(error_of(kBase + "[walls.bottom]\nposition = 0\nvelocity = 0.1\n") ==
          "t.toml:8:12: walls.bottom.velocity: only allowed with mode = \"velocity\"");
  }
  SECTION("both duration and steps, or neither") {
    const std::string grain = kBase.substr(0, kBase.find("[run]"));
    CHECK(error_of(grain + "[run]\nduration = 1.0\nsteps = 10\n") ==
          "t.toml:6:9: run.steps: give either \"duration\" or \"steps\", not both");
    CHECK(error_of(grain + "[run]\n") == "t.toml:4:1: [run]: missing \"duration\" or \"steps\"");
    CHECK_THAT(error_of(kBase + "[effects.viscosity]\nnu = 0.1\nt_r = 10\n"), StartsWith("t.toml:8:7: "));
  }
  SECTION("a non-convex polygon, at its vertices, with the polygon's own message") {
    const std::string e = error_of(R"([[grains.polygon]]
vertices = [[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]]
position = [0, 0]
[run]
steps = 1
)");
    CHECK_THAT(e, StartsWith("t.toml:2:12: grains.polygon[0].vertices: "));
    CHECK_THAT(e, Contains("not convex"));
  }
  SECTION("a clockwise polygon") {
    const std::string e = error_of(R"([[grains.polygon]]
position = [0, 0]
vertices = [[-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [0.5, -0.5]]
[run]
steps = 1
)");
    CHECK_THAT(e, StartsWith("t.toml:3:12: grains.polygon[0].vertices: vertices are clockwise"));
  }
  SECTION("a vertex that is not a point") {
    CHECK_THAT(
        error_of(
            "[[grains.polygon]]\nposition = [0, 0]\nvertices = [[0, 0], [1, 0], [1]]\n[run]\nsteps = 1\n"),
        StartsWith("t.toml:3:29: grains.polygon[0].vertices[2]: expected [x, y] (ℓ), got an array of 1"));
  }
  SECTION("a stress-controlled wall without the walls across it (SceneDef's validate)") {
    const std::string e = error_of(
        kBase +
        "[walls.bottom]\nposition = 0.0\n[walls.top]\nmode = \"stress\"\nposition = 5.0\nstress = 1e-3\n");
    CHECK_THAT(e, StartsWith("t.toml:8:1: top wall: a stress-controlled wall needs both walls across it"));
  }
  SECTION("wall friction without grain friction (validate, at the wall)") {
    CHECK_THAT(error_of(kBase + "[walls.bottom]\nposition = 0.0\nfriction = 0.5\n"),
               StartsWith("t.toml:6:1: bottom wall: wall friction needs [effects.friction]"));
  }
}

TEST_CASE("a bad value is one line at the value, saying what was expected", "[app][scene]") {
  // What is appended to kBase (so it starts on line 6), and the whole message.
  const std::pair<const char*, const char*> cases[] = {
      // unknown key in a table
      {"[integrator]\ndtt = 0.1\n",
       "t.toml:7:1: unknown key \"dtt\" in [integrator]; allowed: \"kind\", \"dt\", \"skin\""},
      // wrong type
      {"[integrator]\ndt = \"fast\"\n", "t.toml:7:6: integrator.dt: expected a number (t_s), got a string"},
      {"[output]\nstates_every = 1.5\n",
       "t.toml:7:16: output.states_every: expected an integer (steps), got a float"},
      {"[effects]\ngravity = [0, -1, 0]\n",
       "t.toml:7:11: effects.gravity: expected [x, y] (ℓ/t_s²), got an array of 3"},
      {"[effects]\nfriction = 0.25\n", "t.toml:7:12: effects.friction: expected a table, got a float"},
      // non-physical values
      {"[model]\nkn = -1.0\n", "t.toml:7:6: model.kn: must be > 0, got -1"},
      {"[effects]\nfriction = { mu = -0.1 }\n", "t.toml:7:19: effects.friction.mu: must be ≥ 0, got -0.1"},
      {"[effects]\nviscosity = { nu = -1 }\n", "t.toml:7:20: effects.viscosity.nu: must be ≥ 0, got -1"},
      {"[integrator]\ndt = -0.05\n", "t.toml:7:6: integrator.dt: must be > 0, got -0.05"},
      {"[integrator]\ndt = 0\n", "t.toml:7:6: integrator.dt: must be > 0, got 0"},
      {"[integrator]\ndt = nan\n", "t.toml:7:6: integrator.dt: must be finite, got nan"},
      // a t_r so small that 1/t_r is not a number: named, at t_r
      {"[effects]\nviscosity = { t_r = 1e-320 }\n",
       "t.toml:7:21: effects.viscosity.t_r: too small: the damping rate 1/t_r is not a finite number"},
      // keys that would do nothing: refused, as their siblings are
      {"[output]\ntrack_samples_per_cycle = 3\n",
       "t.toml:7:27: output.track_samples_per_cycle: only allowed with a [protocol] (it is a measurement of "
       "the "
       "experiment)"},
      {"[output]\ntrack_select_cycles = 7\n",
       "t.toml:7:23: output.track_select_cycles: only allowed with a [protocol] (it is a measurement of the "
       "experiment)"},
      // an unknown enum string
      {"[integrator]\nkind = \"gear6\"\n",
       "t.toml:7:8: integrator.kind: unknown value \"gear6\"; expected one of \"gear5\", \"verlet\""},
  };
  for (const auto& [tail, message] : cases) {
    INFO(tail);
    CHECK(error_of(kBase + tail) == message);
  }
}

TEST_CASE("keys that would do nothing where they stand are refused", "[app][scene]") {
  // checkpoint_cycles without a protocol (no cycles); step with one copy (no offset to take).
  CHECK(
      error_of(kBase + "checkpoint_cycles = 3\n") ==
      "t.toml:6:21: run.checkpoint_cycles: only allowed with a [protocol] (a run without one has no cycles)");
  const std::string one_copy = R"([[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.0, 0.5]
step = [5.0, 0.0]
[run]
steps = 10
)";
  CHECK(error_of(one_copy) ==
        "t.toml:4:8: grains.polygon[0].step: only allowed with copies > 1 (it is the offset between copies)");
  CHECK(error_of("[grains.voronoi]\nnx = 2\nny = 2\ncell = 1e300\n[run]\nsteps = 1\n")
            .starts_with("t.toml:4:8: grains.voronoi.cell: must be within 1e-6 ... 1e6 l"));
}

TEST_CASE("a bad initial state of two grains points at the first one's entry", "[app][scene]") {
  // "grains 0 and 1 overlap": located at grain 0's [[grains.polygon]], as "grain 0 ..." messages are.
  const std::string grains = R"([grains]
allow_overlap = true
[[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.0, 0.0]
[[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.5, 0.0]
[run]
steps = 1
)";
  const SceneFile f = parse_scene(grains, "t.toml");
  CHECK(f.locate("initial state: grains 0 and 1 overlap by 50 %") ==
        "t.toml:3:1: initial state: grains 0 and 1 overlap by 50 %");
  CHECK(f.locate("grain 1 is bad") == "t.toml:6:1: grain 1 is bad");
  CHECK(f.locate("grainsize 3") == "t.toml: grainsize 3");
}

TEST_CASE("overlapping explicit grains are an error unless allow_overlap = true", "[app][scene]") {
  const std::string grains = R"([[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.0, 0.5]
[[grains.polygon]]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
position = [0.5, 0.5]
[run]
steps = 1
)";
  CHECK(
      error_of(grains) ==
      "t.toml:4:1: grain 1 (grains.polygon[1]) overlaps grain 0 (grains.polygon[0]) (area 0.5 ℓ²); move them "
      "apart or set [grains] allow_overlap = true");
  CHECK(error_of("[grains]\nallow_overlap = false\n" + grains).starts_with("t.toml:6:1: grain 1"));
  CHECK(parse_scene("[grains]\nallow_overlap = true\n" + grains, "t.toml").scene.grains.size() == 2);

  // Copies of one entry are checked against each other too.
  const std::string e = error_of(R"([[grains.polygon]]
vertices = [[0, 0], [1, 0], [1, 1], [0, 1]]
position = [0, 0]
copies = 3
step = [0.0, 1.0]
[[grains.polygon]]
vertices = [[0, 0], [1, 0], [1, 1], [0, 1]]
position = [0, 0.5]
copies = 2
step = [0, 5]
[run]
steps = 1
)");
  CHECK(
      e.starts_with("t.toml:6:1: grain 3 (grains.polygon[1], copy 0) overlaps grain 0 (grains.polygon[0], "
                    "copy 0) (area 0.5 ℓ²)"));
}

TEST_CASE("a file that cannot be read is a SceneError naming it", "[app][scene]") {
  const std::string missing = "/nonexistent/dir/scene.toml";
  try {
    ratchet::app::load_scene_file(missing);
    FAIL("no error");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()) == missing + ": cannot read file");
  }
  CHECK_THROWS_AS(ratchet::app::load_scene_file(RATCHET_SCENES_DIR), SceneError);  // a directory
}

TEST_CASE("every shipped scene in assets/scenes loads", "[app][scene]") {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(RATCHET_SCENES_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    ++count;
    const std::string path = entry.path().string();
    INFO(path);
    std::optional<SceneFile> f;
    REQUIRE_NOTHROW(f = ratchet::app::load_scene_file(path));  // prints the SceneError's message
    CHECK(f->scene.name != "");
    if (f->protocol) continue;  // runs until its stages are done
    CHECK(f->steps >= 1);
    CHECK(f->steps <= 200'000);  // each runs in a few seconds
  }
  CHECK(count >= 8);
}

TEST_CASE("[output] frames_*: cadences, size, layers and fill, each bad value at its position",
          "[app][scene]") {
  // paper_small.toml ends with its [output] table: what is appended goes into it, from line `next`.
  std::ifstream in(std::string(RATCHET_SCENES_DIR) + "/paper_small.toml");
  REQUIRE(in);
  const std::string paper((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(paper.ends_with("track_samples_per_cycle = 200\n"));
  const std::string next = std::to_string(std::count(paper.begin(), paper.end(), '\n') + 1);
  const auto paper_error = [&](const std::string& tail) {
    try {
      parse_scene(paper + tail, "t.toml");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };

  SECTION("defaults: no frames; the size, layers and fill of `ratchet render`") {
    const SceneFile f = parse_scene(paper, "t.toml");
    CHECK_FALSE(f.output.frames());
    CHECK(f.output.frames_width == 1280);
    CHECK(f.output.frames_height == 960);
    CHECK(f.output.frames_layers == std::vector<std::string>{"grains", "walls", "forces", "sliding",
                                                             "ratchet", "strain", "hud", "scale"});
    CHECK(f.output.frames_fill == "none");
  }
  SECTION("every key read") {
    const SceneFile f =
        parse_scene(paper +
                        "frames_every = 500\nframes_per_cycle = 20\nframes_size = [640, 480]\n"
                        "frames_layers = [\"grains\", \"forces\"]\nframes_fill = \"stress\"\n",
                    "t.toml");
    CHECK(f.output.frames());
    CHECK(f.output.frames_every == 500);
    CHECK(f.output.frames_per_cycle == 20);
    CHECK(f.output.frames_width == 640);
    CHECK(f.output.frames_height == 480);
    CHECK(f.output.frames_layers == std::vector<std::string>{"grains", "forces"});
    CHECK(f.output.frames_fill == "stress");
  }
  SECTION("bad values, at the value (or the array element)") {
    // (Not a frames key, but in the same table: a tracked pair given twice, in either order.)
    CHECK(paper_error("track = [[0, 1], [1, 0]]\n") ==
          "t.toml:" + next +
              ":18: output.track[1]: the pair of grains 0 and 1 is tracked already, as output.track[0]");
    CHECK(paper_error("frames_every = -1\n") ==
          "t.toml:" + next + ":16: output.frames_every: must be ≥ 0, got -1");
    CHECK(paper_error("frames_every = 1.5\n") ==
          "t.toml:" + next + ":16: output.frames_every: expected an integer (steps), got a float");
    CHECK(paper_error("frames_per_cycle = 4001\n") ==
          "t.toml:" + next +
              ":20: output.frames_per_cycle: must be ≤ the steps of a cycle (2 t0 / dt = 4000 in stage "
              "'cycle'), got 4001");
    CHECK(paper_error("frames_every = 10\nframes_size = [1280]\n") ==
          "t.toml:" + std::to_string(std::stoi(next) + 1) +
              ":15: output.frames_size: expected [width, height] in px, got an array of 1");
    CHECK(paper_error("frames_every = 10\nframes_size = [1280, 32]\n") ==
          "t.toml:" + std::to_string(std::stoi(next) + 1) +
              ":22: output.frames_size[1]: must be between 240 and 8192 px, got 32");
    CHECK_THAT(
        paper_error("frames_every = 10\nframes_layers = [\"grains\", \"bogus\"]\n"),
        StartsWith(
            "t.toml:" + std::to_string(std::stoi(next) + 1) +
            ":28: output.frames_layers[1]: unknown layer \"bogus\"; expected one of \"grains\", \"walls\""));
    CHECK(paper_error("frames_every = 10\nframes_layers = []\n") ==
          "t.toml:" + std::to_string(std::stoi(next) + 1) +
              ":17: output.frames_layers: must name at least one layer of \"grains\", \"walls\", \"forces\", "
              "\"sliding\", \"ratchet\", \"strain\", \"hud\", \"scale\"");
    CHECK_THAT(paper_error("frames_every = 10\nframes_fill = \"pressure\"\n"),
               StartsWith("t.toml:" + std::to_string(std::stoi(next) + 1) +
                          ":15: output.frames_fill: unknown value \"pressure\"; expected one of \"none\""));
    CHECK(paper_error("frames_fill = \"stress\"\n") ==
          "t.toml:" + next + ":15: output.frames_fill: only allowed with frames_every or frames_per_cycle");
  }
  SECTION("frames_per_cycle needs a [protocol] with a cycling stage") {
    CHECK(
        error_of(kBase + "[output]\nframes_per_cycle = 10\n") ==
        "t.toml:7:20: output.frames_per_cycle: needs a [protocol] with a \"cycle\" stage (frames are spaced "
        "over its load cycles)");
    CHECK(error_of(kBase + "[output]\nframes_every = 10\n") == "(no error)");
    std::string no_cycle = paper;
    no_cycle.replace(no_cycle.find("kind = \"cycle\""), 14, "kind = \"settle\"");
    no_cycle.erase(no_cycle.find("cycles = 3\n"), 11);
    no_cycle.erase(no_cycle.find("t0 = 200.0\n"), 11);
    no_cycle.erase(no_cycle.find("amplitude = 0.6"), no_cycle.find('\n', no_cycle.find("amplitude = 0.6")) -
                                                         no_cycle.find("amplitude = 0.6") + 1);
    CHECK_THAT(error_of(no_cycle + "frames_per_cycle = 10\n"),
               Contains("output.frames_per_cycle: needs a [[protocol.stage]] with kind = \"cycle\""));
  }
}

TEST_CASE(
    "track_select_cycles beyond the protocol's cycles is an error, a variant with fewer cycles "
    "looks at them all",
    "[app][scene]") {
  std::ifstream in(std::string(RATCHET_SCENES_DIR) + "/paper_small.toml");
  REQUIRE(in);
  std::string paper((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "track_select_cycles = 1\n";
  const std::size_t at = paper.find(key);
  REQUIRE(at != std::string::npos);
  const std::string line = std::to_string(std::count(paper.begin(), paper.begin() + at, '\n') + 1);
  // Its 3 cycles: the choice after cycle 3 is fine, after cycle 4 it would track nothing.
  std::string three = paper, four = paper;
  three.replace(at, key.size(), "track_select_cycles = 3\n");
  four.replace(at, key.size(), "track_select_cycles = 4\n");
  CHECK(parse_scene(three, "t.toml").output.track_select_cycles == 3);
  try {
    parse_scene(four, "t.toml");
    FAIL("no error");
  } catch (const SceneError& e) {
    CHECK(std::string(e.what()) ==
          "t.toml:" + line +
              ":23: output.track_select_cycles: 4 cycles, but the protocol has 3 (the "
              "tracked contacts are chosen after that cycle)");
  }
  // A sweep's variant of 2 cycles chooses after cycle 2; one of more cycles keeps the scene's.
  ratchet::app::SceneVariant fewer, more;
  fewer.cycles = 2, more.cycles = 6;
  CHECK(
      parse_scene(ratchet::app::scene_variant(three, "t.toml", fewer), "v.toml").output.track_select_cycles ==
      2);
  CHECK(
      parse_scene(ratchet::app::scene_variant(three, "t.toml", more), "v.toml").output.track_select_cycles ==
      3);
}

TEST_CASE("protocol stages that no run could meet are refused at the key, before running", "[app][scene]") {
  std::ifstream in(std::string(RATCHET_SCENES_DIR) + "/paper_small.toml");
  REQUIRE(in);
  const std::string paper((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // paper_small.toml with `from` replaced by `to` (the first occurrence), and its error; the text
  // is kept in `text` for at().
  std::string text, text_at;
  std::size_t replaced = 0;
  const auto error_with = [&](const std::string& from, const std::string& to) {
    text = paper;
    const std::size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    replaced = at;
    try {
      parse_scene(text, "t.toml");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  // "t.toml:L:C:" of the first line of the last text from the replacement on that starts with
  // `line` (a table header: the last before it), C the column of its value (after "= "), or 1 for
  // the header. So the expected locations follow the shipped file.
  const auto at = [&](const std::string& line) {
    const bool header = line.rfind("[[", 0) == 0;
    std::size_t start = 0, found = std::string::npos;
    for (int number = 1; start < text.size(); ++number) {
      const std::size_t end = std::min(text.find('\n', start), text.size());
      if (text.compare(start, line.size(), line) == 0 && (header ? start <= replaced : end >= replaced)) {
        const std::size_t eq = text.find("= ", start);
        const std::size_t col = header || eq >= end ? 1 : eq + 2 - start + 1;
        found = 0;
        const std::string where = "t.toml:" + std::to_string(number) + ":" + std::to_string(col) + ":";
        if (!header) return where;
        text_at = where;
      }
      start = end + 1;
    }
    if (found == std::string::npos) FAIL("no line " << line);
    return text_at;
  };
  // The error of error_with(from, to), with its location (at(line)) replaced by "@".
  const auto located = [&](const std::string& from, const std::string& to, const std::string& line) {
    std::string e = error_with(from, to);
    const std::string where = at(line);
    if (e.rfind(where, 0) == 0) e = "@" + e.substr(where.size());
    return e;
  };
  // A name goes into stage-<name>.bin: no '/', nothing a file name or a command line would garble.
  CHECK_THAT(located("name = \"settle\"", "name = \"a/b\"", "name = \"a/b\""),
             StartsWith("@ protocol.stage[0].name: \"a/b\": use letters, digits"));
  CHECK_THAT(error_with("name = \"settle\"", "name = \".hidden\""), Contains("protocol.stage[0].name"));
  CHECK(error_with("name = \"settle\"", "name = \"settle-1.a_b\"") == "(no error)");
  // One cycling stage: a second is refused at its kind.
  CHECK(located("amplitude = 0.6  # Δσ / p0\n",
                "amplitude = 0.6\n\n[[protocol.stage]]\nname = \"more\"\nkind = \"cycle\"\ncycles = 2\nt0 = "
                "200.0\n",
                "kind = \"cycle\"\ncycles = 2") ==
        "@ protocol.stage[4].kind: a second \"cycle\" stage: a protocol has one (cycles.csv, --cycles, the "
        "figures and the sweep's rates each describe one cycling stage)");
  // Short enough for a file name with its temporary suffix: 64 characters, not 65.
  CHECK(error_with("name = \"settle\"", "name = \"" + std::string(64, 's') + "\"") == "(no error)");
  CHECK_THAT(located("name = \"settle\"", "name = \"" + std::string(65, 's') + "\"", "name = \"sss"),
             StartsWith("@ protocol.stage[0].name: a stage name of at most 64 characters"));
  // At rest for longer than the stage may last; the rest checked more rarely than that.
  CHECK(located("hold = 50.0", "hold = 20000.0", "hold = 20000.0") ==
        "@ protocol.stage[0].hold: 20000 t_s, not less than max_duration = 20000 t_s: the stage "
        "could never stay at rest that long");
  CHECK(located("hold = 50.0", "hold = 50.0\ncheck_every = 200001", "check_every = 200001") ==
        "@ protocol.stage[0].check_every: 200001 steps of dt = 0.1 t_s, longer than max_duration = "
        "20000 t_s: the rest would never be checked");
  CHECK(located("hold = 50.0\nmax_duration = 20000.0", "hold = 0.0\nmax_duration = 1.0",
                "[[protocol.stage]]") ==
        "@ protocol.stage[0]: check_every (default): 20 steps of dt = 0.1 t_s, longer than "
        "max_duration = 1 t_s: the rest would never be checked");
  // Compression is to p0 on every wall: gravity would load the bottom wall with the weight too.
  CHECK_THAT(located("kind = \"compress\"", "kind = \"compress\"\ngravity = true", "gravity = true"),
             StartsWith("@ protocol.stage[1].gravity: a compress stage has no gravity"));
  // Runs beyond 1e15 steps, as run.duration and run.steps.
  CHECK_THAT(located("cycles = 3\nt0 = 200.0", "cycles = 3\nt0 = 1e300", "cycles = 3"),
             StartsWith("@ protocol.stage[3].cycles: 3 cycles of 2 t0 = 2e+300 t_s are"));
  CHECK_THAT(error_with("max_duration = 20000.0", "max_duration = 1e300"),
             Contains("protocol.stage[0].max_duration: is 1e+301 steps of dt = 0.1, too many"));
  // A cycle that is not a whole number of steps: at the stage's t0, not at its header.
  CHECK_THAT(located("cycles = 3\nt0 = 200.0", "cycles = 3\nt0 = 200.03", "t0 = 200.03"),
             StartsWith("@ protocol stage 'cycle': a cycle (2 t0 = 400.06 t_s) must be a whole number"));
}

TEST_CASE("a time step below 1e-9 t_s is refused at integrator.dt", "[app][scene]") {
  std::ifstream in(std::string(RATCHET_SCENES_DIR) + "/impact.toml");
  REQUIRE(in);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("dt = 0.02");
  REQUIRE(at != std::string::npos);
  text.replace(at, 9, "dt = 1e-10");
  try {
    parse_scene(text, "t.toml");
    FAIL("no error");
  } catch (const SceneError& e) {
    CHECK_THAT(std::string(e.what()), Contains(": dt must be at least 1e-9 t_s"));
  }
}
