// Reading a run directory back (rundir/run_dir.h).
#include "rundir/run_dir.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "io/atomic_file.h"
#include "io/text.h"

namespace ratchet::app {

namespace fs = std::filesystem;

CsvTable CsvTable::read(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw UsageError(path.string() + ": no such file (the run did not write it)");
  CsvTable t;
  t.path_ = path;
  const std::string text = io::read_file(path);
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f = io::text::split_commas(line);
    if (t.columns_.empty()) {
      t.columns_ = std::move(f);
    } else if (f.size() == t.columns_.size()) {
      t.rows_.push_back(std::move(f));
      t.lines_.push_back(number);
    } else if (!in.eof() || text.back() == '\n') {
      // Only the last line of a running run's table may be torn (written in part, no newline yet).
      throw UsageError(path.string() + ":" + std::to_string(number) + ": " + std::to_string(f.size()) +
                       " fields where the header has " + std::to_string(t.columns_.size()) +
                       " (a damaged table)");
    }
  }
  if (t.columns_.empty()) throw UsageError(path.string() + ": no column line");
  return t;
}

bool CsvTable::has(const std::string& column) const {
  return std::find(columns_.begin(), columns_.end(), column) != columns_.end();
}

std::size_t CsvTable::col(const std::string& column) const {
  const auto it = std::find(columns_.begin(), columns_.end(), column);
  if (it == columns_.end()) throw UsageError(path_.string() + ": no column \"" + column + "\"");
  return static_cast<std::size_t>(it - columns_.begin());
}

double CsvTable::num(std::size_t row, std::size_t c) const {
  const std::string& s = rows_[row][c];
  if (s.empty()) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || std::isspace(static_cast<unsigned char>(s[0])))
    throw UsageError(path_.string() + ":" + std::to_string(lines_[row]) + ": column \"" + columns_[c] +
                     "\" is \"" + s + "\", not a number (a damaged table)");
  return v;
}

std::vector<double> CsvTable::column(const std::string& name) const {
  const std::size_t c = col(name);
  std::vector<double> v(rows_.size());
  for (std::size_t r = 0; r < rows_.size(); ++r) v[r] = num(r, c);
  return v;
}

RateReading ratchet_rate(const CsvTable& t) {
  RateReading r;
  if (t.size() == 0) return r;
  const std::vector<double> n = t.column("N"), g = t.column("gamma"), phi = t.column("phi"),
                            z = t.column("Z");
  r.cycles = static_cast<int>(n.back());
  r.gamma = g.back(), r.phi0 = phi.front(), r.phi = phi.back(), r.z0 = z.front(), r.z = z.back();
  double sn = 0, sg = 0, snn = 0, sng = 0;
  int m = 0;
  for (std::size_t k = 0; k < n.size(); ++k) {
    if (n[k] < 0.5 * r.cycles || n[k] < 1 || !std::isfinite(g[k])) continue;
    sn += n[k], sg += g[k], snn += n[k] * n[k], sng += n[k] * g[k], ++m;
  }
  if (m >= 2) r.rate = (m * sng - sn * sg) / (m * snn - sn * sn);
  return r;
}

std::string json_string_field(const std::string& json, const std::string& key) {
  const std::string tag = "\"" + key + "\": \"";
  std::size_t at = json.find(tag);
  if (at == std::string::npos) return "";
  std::string out;
  for (at += tag.size(); at < json.size() && json[at] != '"'; ++at) {
    if (json[at] != '\\' || at + 1 >= json.size()) {
      out += json[at];
      continue;
    }
    const char e = json[++at];
    switch (e) {
      case 'n':
        out += '\n';
        break;
      case 't':
        out += '\t';
        break;
      case 'r':
        out += '\r';
        break;
      case 'u': {
        // \uXXXX: four hex digits, written back as UTF-8 (Ratchet writes only control characters so).
        unsigned code = 0;
        for (int d = 1; d <= 4; ++d) {
          const char h = at + d < json.size() ? json[at + d] : '\0';
          if (!std::isxdigit(static_cast<unsigned char>(h)))
            throw UsageError("run.json: \"" + key + "\" has a bad \\u escape (a damaged file)");
          code = code * 16 + static_cast<unsigned>(std::isdigit(static_cast<unsigned char>(h))
                                                       ? h - '0'
                                                       : (h | 0x20) - 'a' + 10);
        }
        at += 4;
        if (code < 0x80) {
          out += static_cast<char>(code);
        } else if (code < 0x800) {
          out += static_cast<char>(0xC0 | (code >> 6)), out += static_cast<char>(0x80 | (code & 0x3F));
        } else {
          out += static_cast<char>(0xE0 | (code >> 12)),
              out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
          out += static_cast<char>(0x80 | (code & 0x3F));
        }
        break;
      }
      default:
        out += e;
    }
  }
  return out;
}

RunDir::RunDir(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (!fs::exists(dir_ / "run.json", ec))
    throw UsageError(dir_.string() + ": not a run directory (no run.json)");
  const std::string json = io::read_file(dir_ / "run.json");
  const std::string text = json_string_field(json, "scene_text");
  if (text.empty()) throw UsageError((dir_ / "run.json").string() + ": holds no scene_text");
  status_ = json_string_field(json, "status");
  std::string path = json_string_field(json, "scene_path");
  scene_ = std::make_unique<SceneFile>(parse_scene(text, path.empty() ? "run.json" : path));
  auto shapes = std::make_shared<std::vector<ConvexPolygon>>();
  for (const GrainDef& g : scene_->scene.grains) shapes->push_back(g.shape);
  shapes_ = shapes;
  // The strain set's grains: "strain_set": {…, "ids": [i, …]} (absent in runs of older versions
  // and before cycling).
  const std::size_t set = json.find("\"strain_set\": {");
  const std::size_t ids = set == std::string::npos ? set : json.find("\"ids\": [", set);
  if (ids != std::string::npos && ids < json.find('}', set)) {
    std::istringstream list(json.substr(ids + 8, json.find(']', ids) - ids - 8));
    std::string item;
    while (std::getline(list, item, ',')) {
      char* end = nullptr;
      const long i = std::strtol(item.c_str(), &end, 10);
      while (*end == ' ') ++end;
      if (end == item.c_str() || *end != '\0' || i < 0 || i >= static_cast<long>(shapes_->size()))
        throw UsageError((dir_ / "run.json").string() + ": strain_set ids: \"" + item +
                         "\" is not a grain id");
      strain_set_.push_back(static_cast<int>(i));
    }
  }
}

bool RunDir::has(const std::string& file) const {
  std::error_code ec;
  return fs::exists(dir_ / file, ec);
}

const CsvTable& RunDir::table(const std::string& file) const {
  auto it = tables_.find(file);
  if (it == tables_.end()) it = tables_.emplace(file, CsvTable::read(dir_ / file)).first;
  return it->second;
}

std::vector<int> RunDir::frame_cycles() const {
  const CsvTable& g = table("cycle_grains.csv");
  std::set<int> n;
  const std::size_t c = g.col("N");
  for (std::size_t r = 0; r < g.size(); ++r) n.insert(static_cast<int>(g.num(r, c)));
  return {n.begin(), n.end()};
}

bool RunDir::friction() const {
  // As World::has_tangential_memory says of the run's scene.
  return scene_->scene.friction.has_value() || has_wall_friction(scene_->scene);
}

bool RunDir::warn_if_unfinished(const char* command) const {
  if (status_.starts_with("failed")) {
    std::fprintf(stderr,
                 "ratchet %s: warning: %s: the run failed (run.json: %s): its tables end where it stopped\n",
                 command, dir_.c_str(), status_.c_str());
    return true;
  }
  if (status_ != "running") return false;
  std::fprintf(
      stderr,
      "ratchet %s: warning: %s: run.json says the run is still running (or was stopped before its "
      "end): its tables hold what it had written at its last checkpoint, and this does not follow it\n",
      command, dir_.c_str());
  return true;
}

Frame RunDir::cycle_frame(int n) const {
  const CsvTable& g = table("cycle_grains.csv");
  const CsvTable& k = table("cycle_contacts.csv");
  Frame f;
  f.shapes = shapes_;
  f.strain_set = strain_set_;
  f.hud.reference = "the start of cycling (N = 0)";  // cycle_grains.csv's ux, uy, rotation
  f.friction = friction();
  const std::size_t count = shapes_->size();
  f.grains.resize(count);
  const std::size_t cn = g.col("N"), ci = g.col("i"), cx = g.col("x"), cy = g.col("y"), ca = g.col("angle"),
                    cux = g.col("ux"), cuy = g.col("uy"), cr = g.col("rotation"), cs = g.col("step");
  std::size_t found = 0;
  for (std::size_t r = 0; r < g.size(); ++r) {
    if (static_cast<int>(g.num(r, cn)) != n) continue;
    const auto i = static_cast<std::size_t>(g.num(r, ci));
    if (i >= count) throw UsageError(g.path().string() + ": grain id out of range for the run's scene");
    FrameGrain& fg = f.grains[i];
    fg.position = Vec2(g.num(r, cx), g.num(r, cy));
    fg.angle = g.num(r, ca);
    fg.displacement = Vec2(g.num(r, cux), g.num(r, cuy));
    fg.rotation = g.num(r, cr);
    f.step = static_cast<std::int64_t>(g.num(r, cs));
    ++found;
  }
  if (found != count)
    throw UsageError(g.path().string() + ": no complete cycle " + std::to_string(n) + " (" +
                     std::to_string(found) + " of " + std::to_string(count) + " grains)");
  f.time = static_cast<double>(f.step) * scene_->scene.dt;
  const std::size_t kn = k.col("N"), ki = k.col("i"), kj = k.col("j"), kx = k.col("x"), ky = k.col("y"),
                    knx = k.col("nx"), kny = k.col("ny"), kfn = k.col("fn"), kft = k.col("ft"),
                    kxi = k.col("xi"), kdxi = k.col("dxi"), ksl = k.col("sliding");
  static const char* kSides[] = {"bottom", "top", "left", "right"};
  for (std::size_t r = 0; r < k.size(); ++r) {
    if (static_cast<int>(k.num(r, kn)) != n) continue;
    FrameContact c;
    c.i = static_cast<int>(k.num(r, ki));
    const std::string& j = k.text(r, kj);
    c.wall = -1;
    for (int s = 0; s < 4; ++s)
      if (j == kSides[s]) c.wall = s;
    c.j = c.wall >= 0 ? -1 - c.wall : std::atoi(j.c_str());
    c.point = Vec2(k.num(r, kx), k.num(r, ky));
    c.normal = Vec2(k.num(r, knx), k.num(r, kny));
    c.fn = k.num(r, kfn), c.ft = k.num(r, kft), c.xi = k.num(r, kxi), c.dxi_cycle = k.num(r, kdxi);
    c.sliding = k.text(r, ksl) == "1";
    f.contacts.push_back(c);
  }
  derive_grain_fields(f);
  // Walls: the box of the cycles table at this step.
  if (has("cycles.csv")) {
    const CsvTable& cy2 = table("cycles.csv");
    const std::size_t cN = cy2.col("N"), cw = cy2.col("width"), ch = cy2.col("height");
    for (std::size_t r = 0; r < cy2.size(); ++r) {
      if (static_cast<int>(cy2.num(r, cN)) != n) continue;
      const auto& walls = scene_->scene.walls;
      // Fixed walls stay where the scene put them; the loaded ones are the box size away.
      const double left = walls[2] ? walls[2]->position : 0.0, bottom = walls[0] ? walls[0]->position : 0.0;
      f.walls[2] = left, f.walls[3] = left + cy2.num(r, cw);
      f.walls[0] = bottom, f.walls[1] = bottom + cy2.num(r, ch);
      f.hud.cycle = n;
      f.hud.gamma = cy2.num(r, cy2.col("gamma"));
      f.hud.phi = cy2.num(r, cy2.col("phi"));
      f.hud.sigma1_over_p0 = cy2.num(r, cy2.col("sigma1")) / p0();
      f.hud.stage = "cycle";
      f.hud.t_over_t0 = 2.0 * n;
    }
  }
  return f;
}

double RunDir::p0() const {
  return scene_->protocol ? scene_->protocol->p0 : std::nan("");
}
double RunDir::mu() const {
  return scene_->scene.friction ? scene_->scene.friction->mu : std::nan("");
}
double RunDir::t0() const {
  if (scene_->protocol)
    for (const StageDef& st : scene_->protocol->stages)
      if (st.kind == StageKind::kCycle) return st.t0;
  return std::nan("");
}

}  // namespace ratchet::app
