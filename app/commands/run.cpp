// `ratchet run`: a scene file run to its end, into a run directory (states.csv, contacts.csv,
// run.json, checkpoint.bin), resumable from its last checkpoint with byte-identical outputs.
//
// What a run killed at any moment leaves. The CSVs grow under a working name (states.csv.partial,
// contacts.csv.partial). At each checkpoint (step 0, every --checkpoint-every steps) they are
// fsynced and copied to their final names, then checkpoint.bin is replaced, then run.json; at the
// end they are renamed to their final names, then the last checkpoint.bin and run.json are
// written. So the final names always hold complete rows up to a checkpoint, and a working file
// (or, once it is renamed, the final file) holds at least every row up to checkpoint.bin's step.
// --resume restores checkpoint.bin at step c, keeps the rows of steps <= c of each CSV, drops the
// rest (rows past c, a torn last line) and goes on appending: the rows are a function of the
// state, and the state after c is the same as in an uninterrupted run, so the files are too.
#include <unistd.h>

#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "commands/commands.h"
#include "io/atomic_file.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RunOptions {
  std::string scene;
  std::string out;  ///< empty: out/<scene file stem>
  int threads = 1;
  bool resume = false;
  std::int64_t checkpoint_every = 10000;
  std::int64_t stop_after = 0;  ///< testing aid: stop after this step as if killed (0 = never)
};

constexpr const char* kCheckpoint = "checkpoint.bin";
constexpr const char* kLastGood = "checkpoint-last-good.bin";
constexpr const char* kRunJson = "run.json";
constexpr const char* kStatesHeader = "step,t,kind,id,x,y,angle,vx,vy,omega,stress,force\n";
constexpr const char* kContactsHeader = "step,t,i,j,x,y,nx,ny,area,fn,ft,xi_elastic,xi_total,sliding\n";
constexpr const char* kStatesNotes =
    "# units: t in t_s; x, y in ℓ; angle in rad; vx, vy in ℓ/t_s; omega in rad/t_s; stress in k_n; force in "
    "k_n ℓ\n"
    "# walls: x (left, right) or y (bottom, top) is the wall line, vx or vy its velocity; stress is the "
    "applied "
    "stress, force the grains' push on the wall\n";
constexpr const char* kContactsNotes =
    "# units: t in t_s; x, y in ℓ; area in ℓ²; fn, ft in k_n ℓ; xi_elastic, xi_total in ℓ\n"
    "# i: grain id; j: the other grain's id or the wall's side; x, y: overlap centroid; (nx, ny): unit "
    "normal, the "
    "force on i along +n; ft along ẑ × n; sliding: 1 at the Coulomb limit\n";

// [SECTION] formatting

/// Appends `v` with 17 significant digits, enough to read back the same double.
void append17(std::string& s, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
  s.append(buf, static_cast<std::size_t>(n));
}

std::string format(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// A JSON number: %.17g, or null where JSON has no number (NaN, infinity).
std::string json_number(double v) {
  std::string s;
  if (!std::isfinite(v)) return "null";
  append17(s, v);
  return s;
}

std::string json_string(std::string_view text) {
  std::string s = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      s += '\\', s += ch;
    } else if (c == '\n') {
      s += "\\n";
    } else if (c == '\t') {
      s += "\\t";
    } else if (c == '\r') {
      s += "\\r";
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      s += buf;
    } else {
      s += ch;
    }
  }
  return s + '"';
}

std::string hex(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, h);
  return buf;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string clock_time(double seconds) {
  const auto s = static_cast<long long>(std::max(0.0, seconds) + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  return buf;
}

/// The scene name for a CSV comment line: control characters (a name may hold a newline) as spaces.
std::string one_line(std::string_view text) {
  std::string s(text);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return s;
}

// [SECTION] rows

/// One row per grain and per wall. Walls: x (left, right) or y (bottom, top) is the wall line and
/// vx or vy its velocity; stress is the applied stress, force what the grains push it with.
void append_states(const World& w, std::string& out) {
  std::string head = std::to_string(w.step_count()) + ',';
  append17(head, w.time());
  const auto fields = [&out](const std::array<std::optional<double>, 8>& values) {
    for (const std::optional<double>& v : values) {
      out += ',';
      if (v) append17(out, *v);
    }
    out += '\n';
  };
  for (int i = 0; i < w.grain_count(); ++i) {
    out += head + ",grain," + std::to_string(i);
    const Vec2 p = w.position(i), v = w.velocity(i);
    fields({p.x(), p.y(), w.angle(i), v.x(), v.y(), w.omega(i), std::nullopt, std::nullopt});
  }
  for (int k = 0; k < kWallCount; ++k) {
    const auto side = static_cast<WallSide>(k);
    if (!w.has_wall(side)) continue;
    const WallView v = w.wall(side);
    out += head + ",wall," + to_string(side);
    const bool along_y = side == WallSide::kBottom || side == WallSide::kTop;
    const std::optional<double> none;
    fields({along_y ? none : v.position, along_y ? v.position : none, none, along_y ? none : v.velocity,
            along_y ? v.velocity : none, none, v.stress, v.contact_force});
  }
}

void append_contacts(const World& w, std::string& out) {
  std::string head = std::to_string(w.step_count()) + ',';
  append17(head, w.time());
  w.for_each_contact([&](const ContactView& c) {
    out += head + ',' + std::to_string(c.i) + ',';
    out += c.wall >= 0 ? std::string(to_string(static_cast<WallSide>(c.wall))) : std::to_string(c.j);
    for (const double v : {c.point.x(), c.point.y(), c.normal.x(), c.normal.y(), c.area, c.fn, c.ft,
                           c.xi_elastic, c.xi_total}) {
      out += ',';
      append17(out, v);
    }
    out += c.sliding ? ",1\n" : ",0\n";
  });
}

// [SECTION] growing CSV files

/// One CSV of the run: written every `every` steps under `<name>.partial`, `<name>` when published.
struct Csv {
  std::string name;
  std::int64_t every = 0;
  std::string header;                ///< comment lines and the column line
  bool rows_at_every_output = true;  ///< states: every output step has rows (what resume checks)
  void (*rows)(const World&, std::string&) = nullptr;
  std::unique_ptr<io::AppendFile> file;
};

/// The part of `text` that a run stopped at `step` had written: the lines before the first data
/// row past `step`, without a torn last line. `last_row` is the step of the last row kept (−1: none).
std::string rows_through(const std::string& text, std::int64_t step, std::int64_t& last_row) {
  last_row = -1;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    if (end == std::string::npos) break;  // torn: the run was killed while writing it
    if (text[at] >= '0' && text[at] <= '9') {
      const std::int64_t row = std::strtoll(text.c_str() + at, nullptr, 10);
      if (row > step) break;
      last_row = row;
    }
    at = end + 1;
  }
  return text.substr(0, at);
}

// [SECTION] progress

/// On a terminal, one line updated at most 4 times a second; otherwise a log line every 10 s.
class Progress {
 public:
  Progress(std::string name, std::int64_t first, std::int64_t total)
      : name_(std::move(name)), tty_(::isatty(STDERR_FILENO) == 1), first_(first), total_(total) {}

  void tick(const World& w) {
    const Clock::time_point now = Clock::now();
    if (now - last_ < (tty_ ? std::chrono::milliseconds(250) : std::chrono::milliseconds(10000))) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const std::int64_t step = w.step_count();
    const double rate = elapsed > 0.0 ? static_cast<double>(step - first_) / elapsed : 0.0;
    const std::string left = rate > 0.0 ? clock_time(static_cast<double>(total_ - step) / rate) : "?";
    std::fprintf(stderr, "%s%s: step %lld/%lld, t = %s, %s steps/s, %s left%s", tty_ ? "\r" : "",
                 name_.c_str(), static_cast<long long>(step), static_cast<long long>(total_),
                 format("%g", w.time()).c_str(), format("%.0f", rate).c_str(), left.c_str(),
                 tty_ ? "\033[K" : "\n");
    std::fflush(stderr);
    shown_ = tty_;
  }
  /// Erases the terminal line before anything else is printed.
  void clear() {
    if (shown_) std::fprintf(stderr, "\r\033[K"), std::fflush(stderr);
    shown_ = false;
  }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  std::string name_;
  bool tty_;
  std::int64_t first_, total_;
  Clock::time_point start_ = Clock::now(), last_ = Clock::now();
  bool shown_ = false;
};

// [SECTION] the run

class Run {
 public:
  Run(const RunOptions& o, SceneFile file, World world)
      : o_(o),
        file_(std::move(file)),
        world_(std::move(world)),
        dir_(o.out.empty() ? fs::path("out") / fs::path(o.scene).stem() : fs::path(o.out)) {
    csvs_[0] = make_csv("states.csv", file_.output.states_every, "one row per grain and per wall",
                        kStatesNotes, kStatesHeader, append_states);
    csvs_[1] = make_csv("contacts.csv", file_.output.contacts_every, "one row per active contact",
                        kContactsNotes, kContactsHeader, append_contacts);
    csvs_[1].rows_at_every_output = false;  // a step may have no contact
  }

  int start() { return o_.resume ? resume() : fresh(); }

 private:
  int fresh() {
    // Nothing of an earlier run in this directory may be taken for part of this one.
    io::ensure_directory(dir_);
    std::error_code ec;
    for (const std::string& name : run_files()) fs::remove(dir_ / name, ec);
    remove_temporaries();
    write_json("running");
    for (Csv& c : csvs_) {
      if (c.every <= 0) continue;
      io::write_atomic(partial(c), c.header);
      c.file = std::make_unique<io::AppendFile>(partial(c));
    }
    write_rows();
    checkpoint();
    return advance();
  }

  int resume() {
    const fs::path json_path = dir_ / kRunJson, cp_path = dir_ / kCheckpoint;
    if (!fs::exists(cp_path))
      throw UsageError(dir_.string() + ": no " + kCheckpoint + " to resume from (run without --resume)");
    if (!fs::exists(json_path))
      throw UsageError(dir_.string() + ": no " + kRunJson + " beside " + kCheckpoint);
    const std::string json = io::read_file(json_path);
    if (json_field(json, "scene_text") != json_string(file_.text))
      throw UsageError(dir_.string() + ": " + o_.scene + " is not the scene this run was started from (" +
                       kRunJson + " holds another text)");
    const std::string bytes = io::read_file(cp_path);
    const auto restored =
        world_.restore_state(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    if (!restored) throw UsageError(cp_path.string() + ": " + restored.error());
    const std::int64_t step = world_.step_count();
    if (step > file_.steps)
      throw UsageError(cp_path.string() + ": checkpoint at step " + std::to_string(step) +
                       ", past the scene's " + std::to_string(file_.steps) + " steps");
    resumed_from_ = checkpoint_step_ = step;
    if (step == file_.steps && json_field(json, "status") == "\"completed\"") {
      std::printf("%s: the run is already complete (%lld steps, state hash %s); nothing to do\n",
                  dir_.c_str(), static_cast<long long>(step), hex(world_.state_hash()).c_str());
      return 0;
    }
    for (Csv& c : csvs_) {
      if (c.every <= 0) continue;
      const fs::path source = fs::exists(partial(c)) ? partial(c) : dir_ / c.name;
      if (!fs::exists(source)) throw UsageError(dir_.string() + ": " + c.name + " is missing");
      std::int64_t last_row = -1;
      const std::string kept = rows_through(io::read_file(source), step, last_row);
      const bool complete = !c.rows_at_every_output || last_row == step - step % c.every;
      if (!kept.starts_with(c.header) || !complete)
        throw UsageError(source.string() + ": does not hold this scene's rows up to the checkpoint's step " +
                         std::to_string(step));
      io::write_atomic(partial(c), kept);
      c.file = std::make_unique<io::AppendFile>(partial(c));
    }
    std::error_code ec;
    fs::remove(dir_ / kLastGood, ec);
    remove_temporaries();
    return advance();
  }

  /// Steps to the end, writing rows and checkpoints on the way.
  int advance() {
    Progress progress(one_line(file_.scene.name), world_.step_count(), file_.steps);
    while (world_.step_count() < file_.steps) {
      if (!world_.step()) {
        progress.clear();
        return failed(progress.elapsed());
      }
      const std::int64_t step = world_.step_count();
      write_rows();
      if (step % o_.checkpoint_every == 0 && step < file_.steps) {
        wall_seconds_ = progress.elapsed();
        checkpoint();
      }
      if (step == o_.stop_after && step < file_.steps) {
        progress.clear();
        std::printf("stopped after step %lld, as if killed (--stop-after)\n", static_cast<long long>(step));
        return 0;
      }
      progress.tick(world_);
    }
    progress.clear();
    wall_seconds_ = progress.elapsed();
    for (Csv& c : csvs_)
      if (c.file) c.file->finish(dir_ / c.name), c.file.reset();
    write_checkpoint(kCheckpoint, world_.save_state());
    checkpoint_step_ = world_.step_count();
    write_json("completed");
    summary();
    return 0;
  }

  int failed(double wall_seconds) {
    wall_seconds_ = wall_seconds;
    const Failure& f = *world_.failure();
    for (Csv& c : csvs_)
      if (c.file) c.file->finish(dir_ / c.name), c.file.reset();
    write_checkpoint(kLastGood, world_.save_last_good_state());
    std::string message = f.message;
    for (char& ch : message)
      if (ch == '\n') ch = ' ';
    write_json("failed: " + message, f.step - 1);
    std::fprintf(stderr, "ratchet: %s: %s\n", o_.scene.c_str(), message.c_str());
    std::printf("stopped at step %lld; wrote %s (state of step %lld) and %s\n",
                static_cast<long long>(f.step), (dir_ / kLastGood).c_str(),
                static_cast<long long>(world_.step_count()), (dir_ / kRunJson).c_str());
    return 1;
  }

  void write_rows() {
    const std::int64_t step = world_.step_count();
    for (Csv& c : csvs_) {
      if (!c.file || step % c.every != 0) continue;
      rows_.clear();
      c.rows(world_, rows_);
      c.file->append(rows_);
    }
  }

  /// The CSVs up to now made durable and published, then checkpoint.bin, then run.json.
  void checkpoint() {
    for (Csv& c : csvs_)
      if (c.file) io::copy_atomic(partial(c), dir_ / c.name, c.file->sync());
    write_checkpoint(kCheckpoint, world_.save_state());
    checkpoint_step_ = world_.step_count();
    write_json("running");
  }

  void write_checkpoint(const char* name, const std::vector<std::uint8_t>& bytes) {
    io::write_atomic(dir_ / name,
                     std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }

  /// run.json, one field a line (resume reads `status` and `scene_text` back with json_field).
  void write_json(const std::string& status, std::optional<std::int64_t> steps_done = std::nullopt) {
    const std::int64_t done = steps_done.value_or(world_.step_count());
    const std::int64_t this_run = done - resumed_from_.value_or(0);
    int wall_contacts = 0;
    world_.for_each_contact([&](const ContactView& c) { wall_contacts += c.wall >= 0; });
    const StepProfile& p = world_.profile();
    const bool running = status == "running";
    std::string j = "{\n";
    const auto field = [&j](const char* key, const std::string& value) {
      j += std::string("  \"") + key + "\": " + value + ",\n";
    };
    field("ratchet_version", json_string(RATCHET_VERSION));
    field("status", json_string(status));
    field("scene_path", json_string(o_.scene));
    field("scene_name", json_string(file_.scene.name));
    field("grains", std::to_string(world_.grain_count()));
    field("threads", std::to_string(world_.threads()));
    field("dt", json_number(file_.scene.dt));
    field("steps_total", std::to_string(file_.steps));
    field("steps_done", std::to_string(done));
    field("simulated_time", json_number(static_cast<double>(done) * file_.scene.dt));
    field("checkpoint_step", checkpoint_step_ < 0 ? "null" : std::to_string(checkpoint_step_));
    field("checkpoint_every", std::to_string(o_.checkpoint_every));
    field("resumed_from_step", resumed_from_ ? std::to_string(*resumed_from_) : "null");
    field("started_utc", json_string(started_utc_));
    field("ended_utc", running ? "null" : json_string(utc_now()));
    field("wall_seconds", format("%.6g", wall_seconds_));
    field("steps_per_second", wall_seconds_ > 0.0
                                  ? format("%.6g", static_cast<double>(this_run) / wall_seconds_)
                                  : std::string("null"));
    field("kinetic_energy", json_number(world_.kinetic_energy()));
    field("contacts", "{\"grain_grain\": " + std::to_string(world_.contact_count()) +
                          ", \"grain_wall\": " + std::to_string(wall_contacts) + "}");
    field("state_hash", json_string(hex(world_.state_hash())));
    field("profile_seconds",
          "{\"predict\": " + format("%.6g", p.predict) + ", \"neighbours\": " + format("%.6g", p.neighbours) +
              ", \"contacts\": " + format("%.6g", p.contacts) + ", \"walls\": " + format("%.6g", p.walls) +
              ", \"integrate\": " + format("%.6g", p.integrate) +
              ", \"total\": " + format("%.6g", p.total()) + "}");
    field("profile_counts",
          "{\"steps\": " + std::to_string(p.steps) + ", \"pair_checks\": " + std::to_string(p.pair_checks) +
              ", \"contact_updates\": " + std::to_string(p.contact_updates) + ", \"wall_contacts\": " +
              std::to_string(p.wall_contacts) + ", \"rebuilds\": " + std::to_string(p.rebuilds) + "}");
    field("states_every", std::to_string(file_.output.states_every));
    field("contacts_every", std::to_string(file_.output.contacts_every));
    j += "  \"scene_text\": " + json_string(file_.text) + "\n}\n";
    io::write_atomic(dir_ / kRunJson, j);
  }

  /// The raw value of a one-line field of run.json as write_json writes it ("" if absent).
  static std::string json_field(const std::string& json, const std::string& key) {
    const std::string tag = "\n  \"" + key + "\": ";
    const std::size_t at = json.find(tag);
    if (at == std::string::npos) return "";
    const std::size_t from = at + tag.size(), end = json.find('\n', from);
    std::string value = json.substr(from, end == std::string::npos ? std::string::npos : end - from);
    if (!value.empty() && value.back() == ',') value.pop_back();
    return value;
  }

  void summary() const {
    int contacts = 0, wall_contacts = 0;
    world_.for_each_contact([&](const ContactView& c) { ++contacts, wall_contacts += c.wall >= 0; });
    const std::int64_t steps = world_.step_count(), this_run = steps - resumed_from_.value_or(0);
    std::printf("%s: %lld steps", one_line(file_.scene.name).c_str(), static_cast<long long>(steps));
    if (resumed_from_) std::printf(" (resumed at step %lld)", static_cast<long long>(*resumed_from_));
    std::printf(
        ", t = %s t_s, wall time %s s, %s steps/s, %d thread%s\n", format("%g", world_.time()).c_str(),
        format("%.3g", wall_seconds_).c_str(),
        format("%.0f", wall_seconds_ > 0.0 ? static_cast<double>(this_run) / wall_seconds_ : 0.0).c_str(),
        world_.threads(), world_.threads() == 1 ? "" : "s");
    std::printf("  final kinetic energy  %s k_n l^2\n", format("%.6g", world_.kinetic_energy()).c_str());
    std::printf("  final contacts        %d (%d grain-grain, %d grain-wall)\n", contacts,
                contacts - wall_contacts, wall_contacts);
    std::printf("  state hash            %s\n", hex(world_.state_hash()).c_str());
    std::string files;
    for (const Csv& c : csvs_)
      if (c.every > 0) files += c.name + ", ";
    std::printf("  wrote %s/{%s%s, %s}\n", dir_.c_str(), files.c_str(), kRunJson, kCheckpoint);
  }

  /// A CSV and its header: a line naming the scene and the cadence, `notes`, the column line.
  Csv make_csv(std::string name, std::int64_t every, const char* what, const char* notes, const char* columns,
               void (*rows)(const World&, std::string&)) const {
    std::string header = "# ratchet " + name + ": scene \"" + one_line(file_.scene.name) + "\", " + what +
                         " every " + std::to_string(every) + " steps (dt = " + format("%g", file_.scene.dt) +
                         " t_s)\n" + notes + columns;
    return {std::move(name), every, std::move(header), true, rows, nullptr};
  }

  fs::path partial(const Csv& c) const { return dir_ / (c.name + ".partial"); }

  /// Every file name a run writes into its directory.
  std::vector<std::string> run_files() const {
    std::vector<std::string> names = {kCheckpoint, kLastGood, kRunJson};
    for (const Csv& c : csvs_) names.push_back(c.name), names.push_back(c.name + ".partial");
    return names;
  }

  /// Removes what a killed write_atomic may have left of the run's files.
  void remove_temporaries() const {
    std::error_code ec;
    std::vector<fs::path> stale;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec))
      for (const std::string& name : run_files())
        if (e.path().filename().string().starts_with(name + ".tmp.")) stale.push_back(e.path());
    for (const fs::path& p : stale) fs::remove(p, ec);
  }

  const RunOptions& o_;
  SceneFile file_;
  World world_;
  fs::path dir_;
  std::array<Csv, 2> csvs_;
  std::string rows_;
  std::string started_utc_ = utc_now();
  std::optional<std::int64_t> resumed_from_;
  std::int64_t checkpoint_step_ = -1;
  double wall_seconds_ = 0.0;
};

int run_scene(const RunOptions& o) {
  SceneFile file = load_scene_file(o.scene);
  auto made = World::create(file.scene);
  if (!made) throw UsageError(o.scene + ": " + made.error());
  World world = std::move(made).value();
  world.set_threads(o.threads);
  Run run(o, std::move(file), std::move(world));
  return run.start();
}

}  // namespace

void add_run_command(CLI::App& app, Runner& run) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* sub =
      app.add_subcommand("run", "Run a scene file and write its states, contacts and checkpoints");
  sub->add_option("scene", opts->scene, "scene file (TOML, see README.md: Scene files)")->required();
  sub->add_option("-o,--out", opts->out, "run directory (default: out/<scene file stem>)");
  sub->add_option("--threads", opts->threads, "threads for the contact loop (results are the same for any)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  sub->add_flag("--resume", opts->resume, "continue the run in the run directory from its checkpoint.bin");
  sub->add_option("--checkpoint-every", opts->checkpoint_every, "write checkpoint.bin every this many steps")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62))
      ->capture_default_str();
  sub->add_option("--stop-after", opts->stop_after, "testing aid: stop after this step as if killed")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62))
      ->group("");
  sub->footer(
      "Example: ratchet run assets/scenes/impact.toml -o out/impact\n"
      "Writes states.csv, contacts.csv (cadences from the scene's [output]), run.json and checkpoint.bin;\n"
      "a killed run continues with --resume and ends with the same files. Exit codes: 0 done, 1 the run\n"
      "failed (numerical failure: checkpoint-last-good.bin is written; or an I/O error), 2 bad usage or "
      "scene.");
  sub->callback([opts, &run] { run = [opts] { return run_scene(*opts); }; });
}

}  // namespace ratchet::app
