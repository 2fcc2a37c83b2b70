// Scene files: TOML text → SceneFile. Every TOML table is read through a Table, which knows the
// table's name (for messages) and its allowed keys, so that reading a table is a short list of typed
// reads, and a key the loader does not know is always an error: a typo must never silently run a
// different experiment.
//
// [SECTION] index: messages · Table (the reader) · grains · walls, effects and the rest · entry points
#include "scene/scene_file.h"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <climits>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ratchet/sim/core/random.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/geometry/voronoi.h"

#if !TOML_EXCEPTIONS
#error "the scene loader reports toml++ parse errors from toml::parse_error: toml++ needs exceptions"
#endif

namespace ratchet::app {

namespace {

using Keys = std::initializer_list<std::string_view>;

/// More grains than a scene of this tool needs (the Voronoi generator's own limit).
constexpr std::int64_t kMaxGrains = 1'000'000;
/// More steps than any run could take; also keeps the step count exact in a double.
constexpr double kMaxSteps = 1e15;

// [SECTION] messages

/// "file:line:column: " (1-based; 1:1 where toml++ knows no position).
std::string location(const std::string& file, const toml::source_region& at) {
  const auto line = std::max<toml::source_index>(at.begin.line, 1);
  const auto column = std::max<toml::source_index>(at.begin.column, 1);
  return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

std::string join_quoted(const std::vector<std::string_view>& words) {
  std::string out;
  for (const std::string_view w : words) out += (out.empty() ? "\"" : ", \"") + std::string(w) + "\"";
  return out;
}

template <std::size_t N>
std::vector<std::string_view> as_list(const std::array<std::string_view, N>& names) {
  return std::vector<std::string_view>(names.begin(), names.end());
}

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// " (unit)", or nothing for a dimensionless value.
std::string in_unit(std::string_view unit) {
  return unit.empty() ? "" : " (" + std::string(unit) + ")";
}

const char* type_name(const toml::node& n) {
  static_assert(
      static_cast<int>(toml::node_type::table) == 1 && static_cast<int>(toml::node_type::date_time) == 9,
      "toml::node_type is not the order of kNames");
  static constexpr const char* kNames[] = {"nothing", "a table",   "an array", "a string", "an integer",
                                           "a float", "a boolean", "a date",   "a time",   "a date-time"};
  return kNames[static_cast<int>(n.type())];
}

// [SECTION] Table: one TOML table being read

enum class Bound { kAny, kNonNegative, kPositive };

/// A TOML table with its dotted name ("walls.bottom", "" for the top level) and the file it came
/// from. Construction refuses keys outside `allowed` and checks that every `required` key is there;
/// each read returns std::nullopt for an absent key and throws SceneError for a value of the wrong
/// type or out of range, at that value's position.
class Table {
 public:
  Table(const toml::table& table, std::string name, const std::string& file, Keys allowed, Keys required = {})
      : table_(&table), name_(std::move(name)), file_(&file) {
    const auto before = [](const toml::key& a, const toml::key& b) {
      return std::pair(a.source().begin.line, a.source().begin.column) <
             std::pair(b.source().begin.line, b.source().begin.column);
    };
    const toml::key* unknown = nullptr;  // the first one in the file
    for (const auto& [key, value] : table) {
      if (std::find(allowed.begin(), allowed.end(), key.str()) != allowed.end()) continue;
      if (!unknown || before(key, *unknown)) unknown = &key;
    }
    if (unknown)
      throw SceneError(location(file, unknown->source()) + "unknown key \"" + std::string(unknown->str()) +
                       "\" in " + label() + "; allowed: " + join_quoted(allowed));
    for (const std::string_view key : required) require(key);
  }

  const toml::table& node() const { return *table_; }
  const toml::node* get(std::string_view key) const { return table_->get(key); }
  bool has(std::string_view key) const { return get(key) != nullptr; }
  /// The dotted path of one of this table's keys, for messages.
  std::string path(std::string_view key) const {
    return name_.empty() ? std::string(key) : name_ + "." + std::string(key);
  }
  /// "[walls.bottom]", "grains.polygon[2]" or "the top level".
  std::string label() const {
    if (name_.empty()) return "the top level";
    return name_.back() == ']' ? name_ : "[" + name_ + "]";
  }

  [[noreturn]] void fail_at(const toml::node& at, const std::string& what) const {
    throw SceneError(location(*file_, at.source()) + what);
  }
  /// An error at the value of `key` (which must be present).
  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    fail_at(*get(key), path(key) + ": " + what);
  }
  /// An error at the table itself.
  [[noreturn]] void fail_here(const std::string& what) const { fail_at(*table_, label() + ": " + what); }

  /// `when` says why the key is needed, e.g. " (mode = \"stress\")".
  void require(std::string_view key, std::string_view when = {}) const {
    if (!has(key)) fail_here("missing required key \"" + std::string(key) + "\"" + std::string(when));
  }
  /// `key` may only be given when `allowed`, i.e. `when`.
  void only_if(std::string_view key, bool allowed, std::string_view when) const {
    if (has(key) && !allowed) fail(key, "only allowed with " + std::string(when));
  }
  /// Exactly one of the two keys must be given; returns that one.
  std::string_view one_of(std::string_view a, std::string_view b) const {
    if (has(a) && has(b))
      fail(b, "give either \"" + std::string(a) + "\" or \"" + std::string(b) + "\", not both");
    if (!has(a) && !has(b)) fail_here("missing \"" + std::string(a) + "\" or \"" + std::string(b) + "\"");
    return has(a) ? a : b;
  }

  // Reads of the value under a key: std::nullopt when the key is absent.
  std::optional<double> number(std::string_view key, std::string_view unit, Bound bound = Bound::kAny) const {
    const toml::node* n = get(key);
    return n ? std::optional(to_number(*n, path(key), unit, bound)) : std::nullopt;
  }
  std::optional<Vec2> vec2(std::string_view key, std::string_view unit) const {
    const toml::node* n = get(key);
    return n ? std::optional(to_vec2(*n, path(key), unit)) : std::nullopt;
  }
  std::optional<Table> table(std::string_view key, Keys allowed, Keys required = {}) const {
    const toml::node* n = get(key);
    return n ? std::optional(to_table(*n, path(key), allowed, required)) : std::nullopt;
  }
  std::optional<std::int64_t> integer(std::string_view key, std::string_view unit, std::int64_t min,
                                      std::int64_t max = std::numeric_limits<std::int64_t>::max()) const;
  std::optional<bool> boolean(std::string_view key) const;
  std::optional<std::string> string(std::string_view key) const;
  /// A string naming one of `options`.
  template <class E>
  std::optional<E> choice(std::string_view key,
                          std::initializer_list<std::pair<std::string_view, E>> options) const;
  /// The entries of an array of tables ([[key]], which must be present), each a Table named "path[k]".
  std::vector<Table> tables(std::string_view key, Keys allowed, Keys required = {}) const;
  /// An array of [x, y] points.
  std::optional<std::vector<Vec2>> points(std::string_view key, std::string_view unit) const;

  // The same checks for a value that is not directly under a key; `what` names it in messages.
  double to_number(const toml::node& n, const std::string& what, std::string_view unit, Bound bound) const;
  Vec2 to_vec2(const toml::node& n, const std::string& what, std::string_view unit) const;
  Table to_table(const toml::node& n, std::string what, Keys allowed, Keys required) const;

 private:
  const toml::table* table_;
  std::string name_;
  const std::string* file_;
};

double Table::to_number(const toml::node& n, const std::string& what, std::string_view unit,
                        Bound bound) const {
  // Integers are numbers too: `dt = 1` means 1.0.
  std::optional<double> v;
  if (const auto* f = n.as_floating_point()) v = f->get();
  if (const auto* i = n.as_integer()) v = static_cast<double>(i->get());
  if (!v) fail_at(n, what + ": expected a number" + in_unit(unit) + ", got " + type_name(n));
  if (!std::isfinite(*v)) fail_at(n, what + ": must be finite, got " + show(*v));
  if (bound == Bound::kPositive && !(*v > 0.0)) fail_at(n, what + ": must be > 0, got " + show(*v));
  if (bound == Bound::kNonNegative && !(*v >= 0.0)) fail_at(n, what + ": must be ≥ 0, got " + show(*v));
  return *v;
}

Vec2 Table::to_vec2(const toml::node& n, const std::string& what, std::string_view unit) const {
  const toml::array* a = n.as_array();
  if (!a || a->size() != 2) {
    const std::string got = a ? "an array of " + std::to_string(a->size()) : type_name(n);
    fail_at(n, what + ": expected [x, y]" + in_unit(unit) + ", got " + got);
  }
  return {to_number(*a->get(0), what + "[0]", unit, Bound::kAny),
          to_number(*a->get(1), what + "[1]", unit, Bound::kAny)};
}

Table Table::to_table(const toml::node& n, std::string what, Keys allowed, Keys required) const {
  const toml::table* t = n.as_table();
  if (!t) fail_at(n, what + ": expected a table, got " + type_name(n));
  return Table(*t, std::move(what), *file_, allowed, required);
}

std::optional<std::int64_t> Table::integer(std::string_view key, std::string_view unit, std::int64_t min,
                                           std::int64_t max) const {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const toml::value<std::int64_t>* v = n->as_integer();
  if (!v) fail(key, "expected an integer" + in_unit(unit) + ", got " + type_name(*n));
  if (v->get() < min || v->get() > max) {
    const std::string range = max == std::numeric_limits<std::int64_t>::max()
                                  ? "≥ " + std::to_string(min)
                                  : "between " + std::to_string(min) + " and " + std::to_string(max);
    fail(key, "must be " + range + ", got " + std::to_string(v->get()));
  }
  return v->get();
}

std::optional<bool> Table::boolean(std::string_view key) const {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, std::string("expected true or false, got ") + type_name(*n));
  return n->as_boolean()->get();
}

std::optional<std::string> Table::string(std::string_view key) const {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, std::string("expected a string, got ") + type_name(*n));
  return n->as_string()->get();
}

template <class E>
std::optional<E> Table::choice(std::string_view key,
                               std::initializer_list<std::pair<std::string_view, E>> options) const {
  const std::optional<std::string> text = string(key);
  if (!text) return std::nullopt;
  std::vector<std::string_view> names;
  for (const auto& [name, value] : options) {
    if (name == *text) return value;
    names.push_back(name);
  }
  fail(key, "unknown value \"" + *text + "\"; expected one of " + join_quoted(names));
}

std::vector<Table> Table::tables(std::string_view key, Keys allowed, Keys required) const {
  const toml::array* list = get(key)->as_array();
  if (!list || list->empty() || !list->is_array_of_tables())
    fail(key, "expected one or more tables [[" + path(key) + "]]");
  std::vector<Table> out;
  for (std::size_t k = 0; k < list->size(); ++k)
    out.push_back(to_table(*list->get(k), path(key) + "[" + std::to_string(k) + "]", allowed, required));
  return out;
}

std::optional<std::vector<Vec2>> Table::points(std::string_view key, std::string_view unit) const {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const toml::array* list = n->as_array();
  if (!list) fail(key, "expected an array of [x, y]" + in_unit(unit) + ", got " + type_name(*n));
  std::vector<Vec2> out;
  for (std::size_t k = 0; k < list->size(); ++k)
    out.push_back(to_vec2(*list->get(k), path(key) + "[" + std::to_string(k) + "]", unit));
  return out;
}

// [SECTION] grains

/// The paper's sample, its centroids spread away from the sample centre by `spread` (a fraction),
/// its lower-left corner (before the spread) at `origin`.
std::int64_t read_voronoi(const Table& v, std::vector<GrainDef>& grains) {
  VoronoiDef def;
  def.nx = static_cast<int>(*v.integer("nx", "", 1, kMaxGrains));
  def.ny = static_cast<int>(*v.integer("ny", "", 1, kMaxGrains));
  if (static_cast<std::int64_t>(def.nx) * def.ny > kMaxGrains)
    v.fail_here("nx × ny = " + std::to_string(static_cast<std::int64_t>(def.nx) * def.ny) +
                " grains, more than " + std::to_string(kMaxGrains));
  def.cell = v.number("cell", "ℓ", Bound::kPositive).value_or(def.cell);
  if (def.cell < 1e-6 || def.cell > 1e6)
    v.fail("cell", "must be within 1e-6 ... 1e6 l (beyond, the cells' vertices are lost to rounding), got " +
                       show(def.cell));
  def.seed = static_cast<std::uint64_t>(v.integer("seed", "", 0).value_or(1));
  const double spread = v.number("spread", "", Bound::kNonNegative).value_or(0.0);
  const Vec2 origin = v.vec2("origin", "ℓ").value_or(Vec2::Zero());

  const Result<VoronoiSample> made = make_voronoi_sample(def);
  if (!made) v.fail_here(made.error());
  const VoronoiSample& sample = made.value();
  const Vec2 centre(0.5 * sample.width, 0.5 * sample.height);
  const std::size_t first = grains.size();
  for (std::size_t i = 0; i < sample.grains.size(); ++i)
    grains.push_back(
        {sample.grains[i], origin + sample.centroids[i] + spread * (sample.centroids[i] - centre)});
  // Random orientations break the tessellation: without them the grains settle back into it (Φ → 1).
  // Each grain's angle is drawn uniformly in [−rotation, rotation] from a stream of the seed, and
  // drawn again (up to 64 times) while it overlaps a grain placed before it.
  const double rotation = v.number("rotation", "rad", Bound::kNonNegative).value_or(0.0);
  if (rotation <= 0.0) return static_cast<std::int64_t>(def.seed);
  Rng rng(def.seed ^ 0x726f746174696f6eull);  // "rotation"
  for (std::size_t i = first; i < grains.size(); ++i) {
    bool placed = false;
    for (int attempt = 0; attempt < 64 && !placed; ++attempt) {
      grains[i].angle = rng.uniform(-rotation, rotation);
      placed = true;
      const Pose pi = Pose::from(grains[i].position, grains[i].angle);
      for (std::size_t j = first; j < i && placed; ++j) {
        if ((grains[i].position - grains[j].position).norm() >
            grains[i].shape.bounding_radius() + grains[j].shape.bounding_radius())
          continue;
        const Overlap o =
            overlap(grains[i].shape, pi, grains[j].shape, Pose::from(grains[j].position, grains[j].angle));
        placed = o.kind == OverlapKind::kSeparate || o.kind == OverlapKind::kTouching;
      }
    }
    if (!placed)
      v.fail("rotation",
             "grain " + std::to_string(i - first) +
                 " overlaps a neighbour at every one of 64 random angles; raise spread or lower rotation");
  }
  return static_cast<std::int64_t>(def.seed);
}

/// Where an explicit grain comes from, for messages.
struct GrainOrigin {
  std::size_t entry = 0;  ///< index of its [[grains.polygon]]
  std::int64_t copy = 0, copies = 1;
};

/// One [[grains.polygon]]: `copies` grains, the k-th at position + k × step.
void read_polygon(const Table& p, std::size_t entry, std::vector<GrainDef>& grains,
                  std::vector<GrainOrigin>& origins) {
  const Result<ConvexPolygon> shape = ConvexPolygon::from_vertices(*p.points("vertices", "ℓ"));
  if (!shape) p.fail("vertices", shape.error());
  // The shape is centred on its centroid, and `position` is where that centroid goes.
  const GrainDef grain{shape.value(), *p.vec2("position", "ℓ"), p.number("angle", "rad").value_or(0.0),
                       p.vec2("velocity", "ℓ/t_s").value_or(Vec2::Zero()),
                       p.number("omega", "rad/t_s").value_or(0.0)};
  const std::int64_t copies = p.integer("copies", "", 1, kMaxGrains).value_or(1);
  if (static_cast<std::int64_t>(grains.size()) + copies > kMaxGrains)
    p.fail("copies", "makes more than " + std::to_string(kMaxGrains) + " grains");
  if (copies > 1) p.require("step", " (copies > 1)");
  p.only_if("step", copies > 1, "copies > 1 (it is the offset between copies)");
  const Vec2 step = p.vec2("step", "ℓ").value_or(Vec2::Zero());
  for (std::int64_t k = 0; k < copies; ++k) {
    grains.push_back(grain);
    grains.back().position += static_cast<double>(k) * step;
    origins.push_back({entry, k, copies});
  }
}

struct GrainOverlap {
  std::size_t first = 0, second = 0;  ///< first < second
  double area = 0.0;
};

/// The overlapping pair with the lowest second index (then first index), if any. A sweep along x
/// over the bounding discs: the exact test runs only on pairs whose discs meet.
std::optional<GrainOverlap> first_overlap(const std::vector<GrainDef>& grains) {
  const auto lo = [&](std::size_t i) { return grains[i].position.x() - grains[i].shape.bounding_radius(); };
  std::vector<std::size_t> order(grains.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return lo(a) < lo(b); });
  std::optional<GrainOverlap> found;
  for (std::size_t a = 0; a < order.size(); ++a) {
    const GrainDef& gi = grains[order[a]];
    const double ri = gi.shape.bounding_radius();
    for (std::size_t b = a + 1; b < order.size() && lo(order[b]) <= gi.position.x() + ri; ++b) {
      const GrainDef& gj = grains[order[b]];
      if ((gi.position - gj.position).norm() > ri + gj.shape.bounding_radius()) continue;
      const Overlap o =
          overlap(gi.shape, Pose::from(gi.position, gi.angle), gj.shape, Pose::from(gj.position, gj.angle));
      // Touching: a common area below what doubles resolve (grains placed edge to edge).
      if (o.kind == OverlapKind::kSeparate || o.kind == OverlapKind::kTouching) continue;
      const GrainOverlap pair{std::min(order[a], order[b]), std::max(order[a], order[b]), o.area};
      if (!found || std::pair(pair.second, pair.first) < std::pair(found->second, found->first)) found = pair;
    }
  }
  return found;
}

void read_polygons(const Table& g, bool allow_overlap, std::vector<GrainDef>& grains) {
  const std::vector<Table> entries =
      g.tables("polygon", {"vertices", "position", "angle", "velocity", "omega", "copies", "step"},
               {"vertices", "position"});
  std::vector<GrainOrigin> origins;
  for (std::size_t e = 0; e < entries.size(); ++e) read_polygon(entries[e], e, grains, origins);
  if (allow_overlap) return;
  const std::optional<GrainOverlap> hit = first_overlap(grains);
  if (!hit) return;
  const auto describe = [&](std::size_t i) {
    const GrainOrigin& o = origins[i];
    const std::string copy = o.copies > 1 ? ", copy " + std::to_string(o.copy) : "";
    return "grain " + std::to_string(i) + " (" + entries[o.entry].label() + copy + ")";
  };
  const Table& second = entries[origins[hit->second].entry];
  second.fail_at(second.node(), describe(hit->second) + " overlaps " + describe(hit->first) + " (area " +
                                    show(hit->area) +
                                    " ℓ²); move them apart or set [grains] allow_overlap = true");
}

/// Returns the Voronoi seed (−1 for explicit grains).
std::int64_t read_grains(const Table& top, SceneDef& s) {
  const Table g = *top.table("grains", {"allow_overlap", "voronoi", "polygon"});
  const bool explicit_grains = g.one_of("voronoi", "polygon") == "polygon";
  g.only_if("allow_overlap", explicit_grains, "[[grains.polygon]] (Voronoi grains never overlap)");
  const bool allow_overlap = g.boolean("allow_overlap").value_or(false);
  if (explicit_grains) {
    read_polygons(g, allow_overlap, s.grains);
    return -1;
  }
  return read_voronoi(
      *g.table("voronoi", {"nx", "ny", "cell", "seed", "spread", "origin", "rotation"}, {"nx", "ny"}),
      s.grains);
}

// [SECTION] walls, effects and the rest

WallDef read_wall(const Table& t) {
  WallDef w;
  w.mode = t.choice<WallMode>("mode", {{"fixed", WallMode::kFixed},
                                       {"velocity", WallMode::kVelocity},
                                       {"stress", WallMode::kStress}})
               .value_or(WallMode::kFixed);
  const bool stress = w.mode == WallMode::kStress;
  t.only_if("velocity", w.mode == WallMode::kVelocity, "mode = \"velocity\"");
  t.only_if("stress", stress, "mode = \"stress\"");
  t.only_if("mass", stress, "mode = \"stress\"");
  if (stress) t.require("stress", " (mode = \"stress\")");
  // A moving wall with no speed given would stand still, a fixed wall by another name.
  if (w.mode == WallMode::kVelocity) t.require("velocity", " (mode = \"velocity\")");
  w.position = *t.number("position", "ℓ");
  w.velocity = t.number("velocity", "ℓ/t_s").value_or(0.0);
  w.stress = t.number("stress", "k_n", Bound::kNonNegative).value_or(0.0);
  w.mass = t.number("mass", "ρ ℓ²", Bound::kPositive).value_or(w.mass);
  w.friction = t.number("friction", "", Bound::kNonNegative).value_or(0.0);
  return w;
}

void read_walls(const Table& top, SceneDef& s) {
  const std::optional<Table> walls = top.table("walls", {"bottom", "top", "left", "right"});
  if (!walls) return;
  for (int w = 0; w < kWallCount; ++w) {
    const std::optional<Table> wall =
        walls->table(to_string(static_cast<WallSide>(w)),
                     {"mode", "position", "velocity", "stress", "mass", "friction"}, {"position"});
    if (wall) s.walls[w] = read_wall(*wall);
  }
}

void read_effects(const Table& top, SceneDef& s) {
  const std::optional<Table> e = top.table("effects", {"gravity", "friction", "viscosity"});
  if (!e) return;
  s.gravity = e->vec2("gravity", "ℓ/t_s²");
  if (const std::optional<Table> f = e->table("friction", {"mu", "kt"})) {
    const FrictionDef d;
    s.friction = FrictionDef{f->number("mu", "", Bound::kNonNegative).value_or(d.mu),
                             f->number("kt", "k_n", Bound::kPositive).value_or(d.kt)};
  }
  if (const std::optional<Table> v = e->table("viscosity", {"nu", "t_r"})) {
    const bool rate = v->one_of("nu", "t_r") == "nu";
    s.viscosity = ViscosityDef{rate ? *v->number("nu", "1/t_s", Bound::kNonNegative)
                                    : 1.0 / *v->number("t_r", "t_s", Bound::kPositive)};
    if (!rate && !std::isfinite(s.viscosity->nu))
      v->fail("t_r", "too small: the damping rate 1/t_r is not a finite number");
  }
}

void read_model(const Table& top, SceneDef& s) {
  const std::optional<Table> m = top.table("model", {"density", "kn"});
  if (!m) return;
  s.density = m->number("density", "ρ", Bound::kPositive).value_or(s.density);
  s.kn = m->number("kn", "k_n", Bound::kPositive).value_or(s.kn);
}

void read_integrator(const Table& top, SceneDef& s) {
  const std::optional<Table> t = top.table("integrator", {"kind", "dt", "skin"});
  if (!t) return;
  s.integrator = t->choice<IntegratorKind>(
                      "kind", {{"gear5", IntegratorKind::kGear5}, {"verlet", IntegratorKind::kVerlet}})
                     .value_or(s.integrator);
  s.dt = t->number("dt", "t_s", Bound::kPositive).value_or(s.dt);
  s.skin = t->number("skin", "ℓ", Bound::kNonNegative).value_or(s.skin);
}

void read_health(const Table& top, HealthDef& h) {
  const std::optional<Table> t =
      top.table("health", {"max_overlap_fraction", "max_kinetic_energy", "check_every"});
  if (!t) return;
  h.max_overlap_fraction =
      t->number("max_overlap_fraction", "", Bound::kPositive).value_or(h.max_overlap_fraction);
  h.max_kinetic_energy =
      t->number("max_kinetic_energy", "k_n ℓ²", Bound::kPositive).value_or(h.max_kinetic_energy);
  h.check_every = static_cast<int>(t->integer("check_every", "steps", 1, INT_MAX).value_or(h.check_every));
}

/// run.steps, or ceil(run.duration / dt). A ratio within a relative 1e-9 of an integer is that
/// integer, so that duration = 1.1, dt = 0.1 (11.000000000000002 in doubles) is 11 steps, not 12.
std::int64_t read_run(const Table& top, double dt, bool protocol, int& checkpoint_cycles) {
  const std::optional<Table> t = top.table("run", {"duration", "steps", "checkpoint_cycles"});
  if (!t) {
    if (!protocol) top.fail_here("missing required table [run] (or a [protocol])");
    return 0;
  }
  const Table& run = *t;
  run.only_if("checkpoint_cycles", protocol, "a [protocol] (a run without one has no cycles)");
  checkpoint_cycles =
      static_cast<int>(run.integer("checkpoint_cycles", "cycles", 1, INT_MAX).value_or(checkpoint_cycles));
  if (protocol) {
    if (run.has("steps")) run.fail("steps", "a scene with a [protocol] runs until its stages are done");
    if (run.has("duration")) run.fail("duration", "a scene with a [protocol] runs until its stages are done");
    return 0;
  }
  if (run.one_of("duration", "steps") == "steps")
    return *run.integer("steps", "", 1, static_cast<std::int64_t>(kMaxSteps));
  const double ratio = *run.number("duration", "t_s", Bound::kPositive) / dt;
  const double nearest = std::round(ratio);
  const double steps = std::abs(ratio - nearest) <= 1e-9 * nearest ? nearest : std::ceil(ratio);
  if (!(steps <= kMaxSteps))
    run.fail("duration", "is " + show(steps) + " steps of dt = " + show(dt) + ", too many");
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(steps));
}

/// [output] frames_*: PNG frames written while the run steps (see OutputDef).
///   frames_every      integer ≥ 0 (steps): a frame at every step that is a multiple of it
///   frames_per_cycle  integer ≥ 0 (frames per load cycle): while cycling, n evenly spaced frames a
///                     cycle, each cycle's start included, plus the end of the last cycle; needs a
///                     [protocol] with a "cycle" stage, and n ≤ 2 t0 / dt
///   frames_size       [width, height] integers (px), 320 … 8192 by 240 … 8192; default [1280, 960]
///   frames_layers     array of layer names (kFrameLayerNames), at least one; default every layer
///   frames_fill       string, one of kGrainFillNames; default "none"
/// The last three only with frames_every or frames_per_cycle.
void read_frames(const Table& t, OutputDef& o, const ProtocolDef* protocol, double dt) {
  o.frames_every = t.integer("frames_every", "steps", 0).value_or(o.frames_every);
  o.frames_per_cycle = static_cast<int>(
      t.integer("frames_per_cycle", "frames per cycle", 0, INT_MAX).value_or(o.frames_per_cycle));
  if (o.frames_per_cycle > 0) {
    if (!protocol)
      t.fail("frames_per_cycle",
             "needs a [protocol] with a \"cycle\" stage (frames are spaced over its load cycles)");
    bool cycling = false;
    for (const StageDef& st : protocol->stages) {
      if (st.kind != StageKind::kCycle) continue;
      cycling = true;
      const double spc = std::round(2.0 * st.t0 / dt);
      if (static_cast<double>(o.frames_per_cycle) > spc)
        t.fail("frames_per_cycle", "must be ≤ the steps of a cycle (2 t0 / dt = " + show(spc) +
                                       " in stage '" + st.name + "'), got " +
                                       std::to_string(o.frames_per_cycle));
    }
    if (!cycling) t.fail("frames_per_cycle", "needs a [[protocol.stage]] with kind = \"cycle\"");
  }
  for (const char* key : {"frames_size", "frames_layers", "frames_fill"})
    t.only_if(key, o.frames(), "frames_every or frames_per_cycle");
  if (const toml::node* n = t.get("frames_size")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2)
      t.fail("frames_size",
             "expected [width, height] in px, got " +
                 (a ? "an array of " + std::to_string(a->size()) : std::string(type_name(*n))));
    int* const side[] = {&o.frames_width, &o.frames_height};
    for (std::size_t k = 0; k < 2; ++k) {
      const toml::node& e = *a->get(k);
      const std::string what = t.path("frames_size") + "[" + std::to_string(k) + "]";
      if (!e.is_integer()) t.fail_at(e, what + ": expected an integer (px), got " + type_name(e));
      const std::int64_t v = e.as_integer()->get(), least = k == 0 ? 320 : 240;  // room for the panel
      if (v < least || v > 8192)
        t.fail_at(e, what + ": must be between " + std::to_string(least) + " and 8192 px, got " +
                         std::to_string(v));
      *side[k] = static_cast<int>(v);
    }
  }
  if (const toml::node* n = t.get("frames_layers")) {
    const toml::array* a = n->as_array();
    if (!a) t.fail("frames_layers", std::string("expected an array of layer names, got ") + type_name(*n));
    if (a->empty())
      t.fail("frames_layers", "must name at least one layer of " + join_quoted(as_list(kFrameLayerNames)));
    o.frames_layers.clear();
    for (std::size_t k = 0; k < a->size(); ++k) {
      const toml::node& e = *a->get(k);
      const std::string what = t.path("frames_layers") + "[" + std::to_string(k) + "]";
      if (!e.is_string()) t.fail_at(e, what + ": expected a layer name (a string), got " + type_name(e));
      const std::string& name = e.as_string()->get();
      if (std::find(kFrameLayerNames.begin(), kFrameLayerNames.end(), name) == kFrameLayerNames.end())
        t.fail_at(e, what + ": unknown layer \"" + name + "\"; expected one of " +
                         join_quoted(as_list(kFrameLayerNames)));
      o.frames_layers.push_back(name);
    }
  }
  if (const std::optional<std::string> fill = t.string("frames_fill")) {
    if (std::find(kGrainFillNames.begin(), kGrainFillNames.end(), *fill) == kGrainFillNames.end())
      t.fail("frames_fill",
             "unknown value \"" + *fill + "\"; expected one of " + join_quoted(as_list(kGrainFillNames)));
    o.frames_fill = *fill;
  }
}

void read_output(const Table& top, OutputDef& o, const ProtocolDef* protocol_def, double dt, int grains) {
  const bool protocol = protocol_def != nullptr;
  const std::optional<Table> t = top.table(
      "output", {"states_every", "contacts_every", "series_every", "cycles", "cycle_contacts", "track",
                 "track_auto", "track_select_cycles", "track_samples_per_cycle", "frames_every",
                 "frames_per_cycle", "frames_size", "frames_layers", "frames_fill"});
  if (!t) return;
  read_frames(*t, o, protocol_def, dt);
  o.states_every = t->integer("states_every", "steps", 0).value_or(o.states_every);
  o.contacts_every = t->integer("contacts_every", "steps", 0).value_or(o.contacts_every);
  for (const char* key : {"series_every", "cycles", "cycle_contacts", "track", "track_auto",
                          "track_select_cycles", "track_samples_per_cycle"})
    t->only_if(key, protocol, "a [protocol] (it is a measurement of the experiment)");
  o.series_every = t->integer("series_every", "steps", 0).value_or(o.series_every);
  o.cycles = t->boolean("cycles").value_or(o.cycles);
  o.cycle_contacts = t->boolean("cycle_contacts").value_or(o.cycle_contacts);
  o.track_auto = static_cast<int>(t->integer("track_auto", "contacts", 0, 10000).value_or(o.track_auto));
  o.track_select_cycles = static_cast<int>(
      t->integer("track_select_cycles", "cycles", 1, 1000000).value_or(o.track_select_cycles));
  o.track_samples_per_cycle =
      static_cast<int>(t->integer("track_samples_per_cycle", "rows per cycle", 1, 1000000)
                           .value_or(o.track_samples_per_cycle));
  if (const toml::node* n = t->get("track")) {
    const toml::array* list = n->as_array();
    if (!list) t->fail("track", std::string("expected an array of [i, j] grain pairs, got ") + type_name(*n));
    for (std::size_t k = 0; k < list->size(); ++k) {
      const toml::node& e = *list->get(k);
      const toml::array* pair = e.as_array();
      const std::string what = t->path("track") + "[" + std::to_string(k) + "]";
      if (!pair || pair->size() != 2 || !pair->get(0)->is_integer() || !pair->get(1)->is_integer())
        t->fail_at(e, what + ": expected a pair of grain ids [i, j]");
      const auto i = pair->get(0)->value<std::int64_t>().value(),
                 j = pair->get(1)->value<std::int64_t>().value();
      if (i < 0 || j < 0 || i >= grains || j >= grains || i == j)
        t->fail_at(e, what + ": grain ids must be two different ids in [0, " + std::to_string(grains) + ")");
      const std::pair<int, int> p{static_cast<int>(std::min(i, j)), static_cast<int>(std::max(i, j))};
      if (const auto seen = std::find(o.track.begin(), o.track.end(), p); seen != o.track.end())
        t->fail_at(e, what + ": the pair of grains " + std::to_string(p.first) + " and " +
                          std::to_string(p.second) + " is tracked already, as " + t->path("track") + "[" +
                          std::to_string(seen - o.track.begin()) + "]");
      o.track.push_back(p);
    }
  }
}

void read_measure(const Table& top, MeasureDef& m, bool protocol) {
  const std::optional<Table> t = top.table("measure", {"strain_radius", "min_contacts"});
  if (!t) return;
  t->only_if("strain_radius", protocol, "a [protocol]");
  t->only_if("min_contacts", protocol, "a [protocol]");
  m.strain_radius = t->number("strain_radius", "ℓ", Bound::kPositive).value_or(m.strain_radius);
  m.min_contacts = static_cast<int>(t->integer("min_contacts", "contacts", 0, 100).value_or(m.min_contacts));
}

StageDef read_stage(const Table& t, double dt) {
  StageDef st;
  st.name = *t.string("name");
  // The name goes into file names (stage-<name>.bin) and command lines (--stop-after-stage).
  if (st.name.empty() || st.name[0] == '.' || !std::all_of(st.name.begin(), st.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
      }))
    t.fail("name", "\"" + st.name + "\": use letters, digits, '-', '_' and '.' (not first)");
  // A file name has at most 255 bytes: stage-<name>.bin.tmp.<pid> must fit (the run would fail as
  // the stage ended, after all its work).
  if (st.name.size() > 64)
    t.fail("name", "a stage name of at most 64 characters (it names stage-<name>.bin), got " +
                       std::to_string(st.name.size()));
  st.kind = *t.choice<StageKind>(
      "kind",
      {{"settle", StageKind::kSettle}, {"compress", StageKind::kCompress}, {"cycle", StageKind::kCycle}});
  const bool cycle = st.kind == StageKind::kCycle;
  const bool rest = !cycle;
  for (const char* key : {"rest_ke", "hold", "max_duration", "check_every"})
    t.only_if(key, rest, "kind = \"settle\" or \"compress\" (a rest criterion)");
  t.only_if("stress_tolerance", st.kind == StageKind::kCompress, "kind = \"compress\"");
  for (const char* key : {"cycles", "t0", "amplitude", "phase"}) t.only_if(key, cycle, "kind = \"cycle\"");
  if (cycle) t.require("cycles", " (kind = \"cycle\")");
  st.gravity = t.boolean("gravity").value_or(false);
  st.rest_ke = t.number("rest_ke", "k_n ℓ²", Bound::kPositive).value_or(st.rest_ke);
  st.stress_tolerance = t.number("stress_tolerance", "p0", Bound::kPositive).value_or(st.stress_tolerance);
  st.hold = t.number("hold", "t_s", Bound::kNonNegative).value_or(st.hold);
  st.max_duration = t.number("max_duration", "t_s", Bound::kPositive).value_or(st.max_duration);
  st.check_every = static_cast<int>(t.integer("check_every", "steps", 1, INT_MAX).value_or(st.check_every));
  st.cycles = static_cast<int>(t.integer("cycles", "", 1, INT_MAX).value_or(0));
  st.t0 = t.number("t0", "t_s", Bound::kPositive).value_or(st.t0);
  st.amplitude = t.number("amplitude", "p0", Bound::kNonNegative).value_or(st.amplitude);
  st.phase = t.number("phase", "rad").value_or(st.phase);
  // What no run of the stage could meet, said before it runs (a key's default: at the stage).
  const auto fail_at = [&t](const char* key, const std::string& what) {
    if (t.has(key)) t.fail(key, what);
    t.fail_here(std::string(key) + " (default): " + what);
  };
  if (rest) {
    if (st.hold >= st.max_duration)
      fail_at("hold", show(st.hold) + " t_s, not less than max_duration = " + show(st.max_duration) +
                          " t_s: the stage could never stay at rest that long");
    if (static_cast<double>(st.check_every) * dt > st.max_duration)
      fail_at("check_every", std::to_string(st.check_every) + " steps of dt = " + show(dt) +
                                 " t_s, longer than max_duration = " + show(st.max_duration) +
                                 " t_s: the rest would never be checked");
    if (!(st.max_duration / dt <= kMaxSteps))
      fail_at("max_duration",
              "is " + show(st.max_duration / dt) + " steps of dt = " + show(dt) + ", too many");
  }
  if (st.kind == StageKind::kCompress && st.gravity)
    t.fail("gravity",
           "a compress stage has no gravity: the bottom wall would carry the weight besides p0, and the "
           "stress tolerance could not be met");
  if (cycle && !(2.0 * st.t0 / dt * st.cycles <= kMaxSteps))
    fail_at("cycles", std::to_string(st.cycles) + " cycles of 2 t0 = " + show(2.0 * st.t0) + " t_s are " +
                          show(2.0 * st.t0 / dt * st.cycles) + " steps of dt = " + show(dt) + ", too many");
  return st;
}

std::optional<ProtocolDef> read_protocol(const Table& top, double dt) {
  const std::optional<Table> t = top.table("protocol", {"p0", "stage"}, {"p0", "stage"});
  if (!t) return std::nullopt;
  ProtocolDef p;
  p.p0 = *t->number("p0", "k_n", Bound::kPositive);
  for (const Table& st : t->tables("stage",
                                   {"name", "kind", "gravity", "rest_ke", "stress_tolerance", "hold",
                                    "max_duration", "check_every", "cycles", "t0", "amplitude", "phase"},
                                   {"name", "kind"})) {
    p.stages.push_back(read_stage(st, dt));
    // One cycling stage: cycles.csv counts its N without a stage column, --cycles sets its count,
    // and the figures and the sweep's rates read one.
    if (p.stages.back().kind == StageKind::kCycle &&
        std::count_if(p.stages.begin(), p.stages.end(),
                      [](const StageDef& d) { return d.kind == StageKind::kCycle; }) > 1)
      st.fail("kind",
              "a second \"cycle\" stage: a protocol has one (cycles.csv, --cycles, the figures and the "
              "sweep's rates each describe one cycling stage)");
  }
  return p;
}

/// The TOML path that a validate() message is about, from the words it starts with.
std::string_view subject_of(std::string_view why) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 14> kSubjects{{
      {"density", "model.density"},
      {"kn", "model.kn"},
      {"dt", "integrator.dt"},
      {"skin", "integrator.skin"},
      {"the scene has no grains", "grains"},
      {"grain ", "grains"},
      {"gravity", "effects.gravity"},
      {"friction", "effects.friction"},
      {"viscosity", "effects.viscosity"},
      {"bottom wall", "walls.bottom"},
      {"top wall", "walls.top"},
      {"left wall", "walls.left"},
      {"right wall", "walls.right"},
      {"health", "health"},
  }};
  for (const auto& [words, path] : kSubjects)
    if (why.starts_with(words)) return path;
  return {};
}

/// The deepest node of the file on the way to `path` (the top level when none of it is there).
const toml::node& nearest_node(const toml::table& root, std::string_view path) {
  while (!path.empty()) {
    if (const toml::node* n = root.at_path(path).node()) return *n;
    const std::size_t dot = path.rfind('.');
    path = dot == std::string_view::npos ? std::string_view{} : path.substr(0, dot);
  }
  return root;
}

toml::table parse_toml(std::string_view text, const std::string& path) {
  try {
    return toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw SceneError(location(path, e.source()) + std::string(e.description()));
  }
}

}  // namespace

// [SECTION] entry points

SceneFile parse_scene(std::string_view text, const std::string& path) {
  const toml::table root = parse_toml(text, path);
  const Table top(root, "", path,
                  {"name", "model", "grains", "walls", "effects", "integrator", "run", "output", "health",
                   "protocol", "measure"},
                  {"grains"});
  SceneFile file;
  file.path = path;
  file.text = std::string(text);
  SceneDef& s = file.scene;
  s.name = top.string("name").value_or(std::filesystem::path(path).stem().string());
  read_model(top, s);
  file.seed = read_grains(top, s);
  read_walls(top, s);
  read_effects(top, s);
  read_integrator(top, s);
  read_health(top, s.health);
  file.protocol = read_protocol(top, s.dt);
  const bool protocol = file.protocol.has_value();
  file.steps = read_run(top, s.dt, protocol, file.checkpoint_cycles);
  read_output(top, file.output, protocol ? &*file.protocol : nullptr, s.dt,
              static_cast<int>(s.grains.size()));
  read_measure(top, file.measure, protocol);
  // What needs more than one field at a time (walls that need their neighbours, …).
  if (const std::string why = validate(s); !why.empty())
    throw SceneError(location(path, nearest_node(root, subject_of(why)).source()) + why);
  // Where each grain is in the file, for messages about a grain of the scene (SceneFile::locate).
  if (const toml::array* list = root.at_path("grains.polygon").as_array()) {
    for (const toml::node& entry : *list) {
      const toml::table* t = entry.as_table();
      const std::int64_t copies = t ? t->get("copies") ? t->get("copies")->value_or(std::int64_t{1}) : 1 : 1;
      file.grain_at.insert(file.grain_at.end(), static_cast<std::size_t>(copies),
                           location(path, entry.source()));
    }
  } else if (const toml::node* vor = root.at_path("grains.voronoi").node()) {
    file.grain_at.assign(s.grains.size(), location(path, vor->source()));
  }
  if (protocol) {
    const Result<Protocol> p = Protocol::create(*file.protocol, s);
    if (!p) {
      std::string at = "protocol";  // the stage the message names, if it names one, and its key
      for (std::size_t k = 0; k < file.protocol->stages.size(); ++k)
        if (p.error().starts_with("protocol stage '" + file.protocol->stages[k].name + "'")) {
          at = "protocol.stage[" + std::to_string(k) + "]";
          // The key a message is about (nearest_node falls back to the stage when it is absent).
          for (const auto& [words, key] :
               {std::pair{"a cycle (2 t0", "t0"}, std::pair{"t0 must", "t0"},
                std::pair{"cycles must", "cycles"}, std::pair{"amplitude (", "amplitude"},
                std::pair{"stress_tolerance must", "stress_tolerance"}})
            if (p.error().find(words) != std::string::npos) {
              at += std::string(".") + key;
              break;
            }
        }
      throw SceneError(location(path, nearest_node(root, at).source()) + p.error());
    }
    // The automatic choice of tracked contacts is made after cycle track_select_cycles: a protocol
    // with fewer cycles would track nothing.
    const int cycles = cycle_count(*file.protocol);
    if (file.output.track_auto > 0 && file.output.track_select_cycles > cycles)
      throw SceneError(location(path, nearest_node(root, "output.track_select_cycles").source()) +
                       "output.track_select_cycles: " + std::to_string(file.output.track_select_cycles) +
                       " cycles, but the protocol has " + std::to_string(cycles) +
                       " (the tracked contacts are chosen after that cycle)");
  }
  return file;
}

int cycle_count(const ProtocolDef& protocol) {
  int cycles = 0;
  for (const StageDef& st : protocol.stages)
    if (st.kind == StageKind::kCycle) cycles += st.cycles;
  return cycles;
}

std::string SceneFile::locate(const std::string& message) const {
  // The first "grain N" (or "grains N and M") of the message.
  for (std::size_t at = message.find("grain"); at != std::string::npos; at = message.find("grain", at + 1)) {
    const std::size_t after = message.compare(at, 7, "grains ") == 0 ? at + 7 : at + 6;
    if (message.compare(at, 6, "grain ") != 0 && message.compare(at, 7, "grains ") != 0) continue;
    const char* digits = message.c_str() + after;
    if (!std::isdigit(static_cast<unsigned char>(*digits))) continue;
    const unsigned long i = std::strtoul(digits, nullptr, 10);
    if (i < grain_at.size()) return grain_at[i] + message;
    break;
  }
  return path + ": " + message;
}

std::string scene_variant(std::string_view text, const std::string& path, const SceneVariant& v) {
  toml::table root = parse_toml(text, path);
  if (v.seed) {
    toml::table* vor = root.at_path("grains.voronoi").as_table();
    if (!vor) throw SceneError(path + ": a seed needs [grains.voronoi] grains");
    vor->insert_or_assign("seed", *v.seed);
  }
  if (v.amplitude || v.t0 || v.cycles) {
    toml::array* stages = root.at_path("protocol.stage").as_array();
    int cycling = 0;
    for (std::size_t k = 0; stages && k < stages->size(); ++k) {
      toml::table* st = stages->get(k)->as_table();
      if (!st || st->get("kind") == nullptr || st->get("kind")->value_or(std::string()) != "cycle") continue;
      ++cycling;
      if (v.amplitude) st->insert_or_assign("amplitude", *v.amplitude);
      if (v.t0) st->insert_or_assign("t0", *v.t0);
      if (v.cycles) st->insert_or_assign("cycles", *v.cycles);
    }
    if (cycling == 0) throw SceneError(path + ": no [[protocol.stage]] with kind = \"cycle\" to vary");
    // Fewer cycles than the automatic choice of tracked contacts looks at: it looks at them all
    // (the variant says so; as `ratchet run --cycles` does).
    toml::table* output = root.at_path("output").as_table();
    const toml::node* select = output ? output->get("track_select_cycles") : nullptr;
    if (v.cycles && select && select->value_or(std::int64_t{0}) > cycling * *v.cycles)
      output->insert_or_assign("track_select_cycles", cycling * *v.cycles);
  }
  std::ostringstream out;
  out << "# generated by ratchet sweep from " << path << "\n" << toml::toml_formatter(root) << "\n";
  parse_scene(out.str(), path + " (variant)");  // must load
  return out.str();
}

std::string read_scene_text(const std::string& path) {
  // A scene is a text file: not a directory, a device (/dev/zero would be read for ever) or a
  // pipe, and not larger than any scene needs (a million explicit grains take about 100 MB).
  constexpr std::uintmax_t kMaxBytes = 256u << 20;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw SceneError(path + ": cannot read file");
  if (!std::filesystem::is_regular_file(status)) throw SceneError(path + ": not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxBytes)
    throw SceneError(path + ": " + std::to_string(size) + " bytes, more than a scene file's 256 MiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot read file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path + ": cannot read file");
  return text.str();
}

SceneFile load_scene_file(const std::string& path) {
  return parse_scene(read_scene_text(path), path);
}

}  // namespace ratchet::app
