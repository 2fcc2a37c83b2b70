// `ratchet run`: a scene file run to its end, into a run directory (states.csv, contacts.csv,
// run.json, checkpoint.bin), resumable from its last checkpoint with byte-identical outputs.
//
// What a run killed at any moment leaves. The CSVs grow under a working name (states.csv.partial,
// contacts.csv.partial). At each checkpoint (step 0, every --checkpoint-every steps) they are
// fsynced and copied to their final names, then run.json is replaced, then checkpoint.bin; at the
// end they are renamed to their final names, then the last run.json and checkpoint.bin are
// written. So the final names always hold complete rows up to a checkpoint, and a working file
// (or, once it is renamed, the final file) holds at least every row up to checkpoint.bin's step.
// --resume restores checkpoint.bin at step c, keeps of each CSV what it held when that checkpoint
// was taken (a protocol run's checkpoint records each table's size; else the rows of steps <= c),
// drops the rest (rows past c, a torn last line) and goes on appending: the rows are a function of
// the state, and the state after c is the same as in an uninterrupted run, so the files are too.
//
// Frames ([output] frames_every, frames_per_cycle; commands/run_frames.h) go through a
// render::Sequence: frames/frame_%06d.png, drawn and encoded on its threads, and frames.csv, one of
// the growing CSVs above. A checkpoint first waits for the frames pushed so far to be on disk; a
// resumed run numbers on from the frames.csv rows it keeps and draws the later frames again.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "commands/commands.h"
#include "commands/experiment.h"
#include "commands/run_frames.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/world/world.h"
#include "rundir/run_dir.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

using namespace io::text;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RunOptions {
  std::string scene;
  std::string out;  ///< empty: out/<scene file stem>
  int threads = 1;
  bool resume = false;
  std::int64_t checkpoint_every = 10000;
  std::int64_t stop_after = 0;   ///< testing aid: stop after this step as if killed (0 = never)
  std::string stop_after_stage;  ///< end the run when this protocol stage is done
  std::string start_from;        ///< a stage checkpoint (stage-<name>.bin) of another run to start from
  int cycles = 0;                ///< > 0: cycles of every cycling stage, instead of the scene's
};

constexpr const char* kCheckpoint = "checkpoint.bin";
constexpr const char* kLastGood = "checkpoint-last-good.bin";
// That state as tables (written with it).
constexpr const char* kLastGoodStates = "last-good-states.csv";
constexpr const char* kLastGoodContacts = "last-good-contacts.csv";
constexpr const char* kRunJson = "run.json";

/// run.json's stages_done entries (JSON strings, as written) of the stages that ended at or before
/// `step`, the checkpoint's: a resumed run lists every stage of the run, each once.
std::string stage_log_until(const std::string& array, std::int64_t step) {
  std::string out;
  for (std::size_t i = 0; i < array.size(); ++i) {
    if (array[i] != '"') continue;
    std::size_t j = i + 1;
    while (j < array.size() && array[j] != '"') j += array[j] == '\\' ? 2 : 1;
    if (j >= array.size()) break;
    const std::string entry = array.substr(i, j - i + 1);
    const std::size_t at = entry.find(" done at step ");
    if (at != std::string::npos && std::strtoll(entry.c_str() + at + 14, nullptr, 10) <= step)
      out += (out.empty() ? "" : ", ") + entry;
    i = j;
  }
  return out;
}

constexpr char kRunMagic[9] = "RATCHETR";  // a run checkpoint: World bytes + experiment state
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

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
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
  std::int64_t every = 0;            ///< cadence in steps; 0 = not written
  std::string header;                ///< comment lines and the column line
  bool rows_at_every_output = true;  ///< states: every output step has rows (what resume checks)
  void (*rows)(const World&, std::string&) = nullptr;  ///< null: rows come from the Experiment
  std::unique_ptr<io::AppendFile> file;
};

// [SECTION] run checkpoints

/// What a run checkpoint says of the run it was taken in, beside the World and the experiment: a
/// hash of its protocol, --cycles applied (the World's own hash covers the model and the grains,
/// so that --start-from can take another run's checkpoint; with this a resume refuses the
/// checkpoint of another run of the same sample, say a sweep's other amplitude or a run with other
/// --cycles), and the size of each table when it was taken (a resume cuts each table there: rows a
/// run writes after a checkpoint for steps before it, as the automatic choice of tracked contacts
/// does, are not kept twice). frames.csv's size is not kept (0): frames leave the checkpoint as it
/// is without them, and its rows are cut by step.
struct RunSection {
  std::uint64_t protocol_hash = 0;
  std::array<std::uint64_t, 8> table_bytes{};

  std::string pack() const {
    std::string out;
    const auto put64 = [&out](std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), 8); };
    put64(protocol_hash), put64(table_bytes.size());
    for (const std::uint64_t b : table_bytes) put64(b);
    return out;
  }
  /// nullopt when the bytes are not a RunSection.
  static std::optional<RunSection> unpack(std::span<const std::uint8_t> in) {
    RunSection r;
    std::size_t at = 0;
    const auto get64 = [&](std::uint64_t& v) {
      if (at + 8 > in.size()) return false;
      std::memcpy(&v, in.data() + at, 8);
      at += 8;
      return true;
    };
    std::uint64_t tables = 0;
    if (!get64(r.protocol_hash) || !get64(tables) || tables != r.table_bytes.size()) return std::nullopt;
    for (std::uint64_t& b : r.table_bytes)
      if (!get64(b)) return std::nullopt;
    if (at != in.size()) return std::nullopt;
    return r;
  }
};

/// World bytes alone (a scene without a protocol), or kRunMagic, the World's bytes, the
/// experiment's state, the RunSection and a checksum (checkpoints written before the RunSection
/// have none: they are read as they were).
std::string pack_checkpoint(const std::vector<std::uint8_t>& world,
                            const std::vector<std::uint8_t>* experiment, const RunSection& run = {}) {
  if (!experiment) return std::string(reinterpret_cast<const char*>(world.data()), world.size());
  std::string out(kRunMagic, 8);
  const auto put64 = [&out](std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), 8); };
  put64(world.size());
  out.append(reinterpret_cast<const char*>(world.data()), world.size());
  put64(experiment->size());
  out.append(reinterpret_cast<const char*>(experiment->data()), experiment->size());
  const std::string section = run.pack();
  put64(section.size());
  out += section;
  put64(fnv1a(out));
  return out;
}

/// The raw value of a one-line field of run.json as Run::write_json writes it ("" if absent).
std::string json_field(const std::string& json, const std::string& key) {
  const std::string tag = "\n  \"" + key + "\": ";
  const std::size_t at = json.find(tag);
  if (at == std::string::npos) return "";
  const std::size_t from = at + tag.size(), end = json.find('\n', from);
  std::string value = json.substr(from, end == std::string::npos ? std::string::npos : end - from);
  if (!value.empty() && value.back() == ',') value.pop_back();
  return value;
}

struct Unpacked {
  std::span<const std::uint8_t> world, experiment;
  std::optional<RunSection> run;  ///< absent in a checkpoint written before it was kept
};
/// Splits a run checkpoint; `experiment` is empty for a World-only checkpoint. Throws UsageError.
Unpacked unpack_checkpoint(const std::string& bytes, const std::string& path, bool want_experiment) {
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  const bool run = bytes.size() >= 8 && std::memcmp(bytes.data(), kRunMagic, 8) == 0;
  if (!run) {
    if (want_experiment) {
      // A World's own checkpoint starts "RATCHETC"; anything else is no checkpoint (or a damaged one).
      const bool world_only = bytes.size() >= 8 && std::memcmp(bytes.data(), "RATCHETC", 8) == 0;
      throw UsageError(path + (world_only
                                   ? ": a checkpoint of a scene without a [protocol], not of this run's"
                               : bytes.empty() ? ": empty: damaged, not a checkpoint"
                                               : ": damaged or not a checkpoint (no checkpoint header)"));
    }
    return {std::span(data, bytes.size()), {}, std::nullopt};
  }
  if (!want_experiment)
    throw UsageError(path + ": a checkpoint of a run with a [protocol]; this scene has none");
  const auto get64 = [&](std::size_t at) {
    std::uint64_t v = 0;
    if (at + 8 <= bytes.size()) std::memcpy(&v, bytes.data() + at, 8);
    return v;
  };
  if (bytes.size() < 8 + 8 + 8 + 8) throw UsageError(path + ": checkpoint is truncated");
  if (fnv1a(std::string_view(bytes).substr(0, bytes.size() - 8)) != get64(bytes.size() - 8))
    throw UsageError(path + ": checkpoint is truncated or corrupt (checksum)");
  const std::uint64_t wn = get64(8);
  if (wn > bytes.size() - 32) throw UsageError(path + ": checkpoint is corrupt");
  const std::uint64_t en = get64(16 + wn);
  if (en > bytes.size()) throw UsageError(path + ": checkpoint is corrupt");
  Unpacked u{std::span(data + 16, wn), std::span(data + 24 + wn, en), std::nullopt};
  if (16 + wn + 8 + en + 8 == bytes.size()) return u;  // no RunSection
  const std::uint64_t rn = get64(24 + wn + en);
  if (rn > bytes.size() || 16 + wn + 8 + en + 8 + rn + 8 != bytes.size())
    throw UsageError(path + ": checkpoint is corrupt");
  u.run = RunSection::unpack(std::span(data + 32 + wn + en, rn));
  if (!u.run) throw UsageError(path + ": checkpoint is corrupt (its run section)");
  return u;
}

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

  /// For a protocol run: stage, cycle, cycles per minute and time left; otherwise steps.
  void tick(const World& w, const Experiment* exp) {
    const Clock::time_point now = Clock::now();
    const std::int64_t step = w.step_count();
    // The rate since the current stage began (stages differ in cost: a loose sample is cheaper),
    // its clock started at the first step of the stage, not at the first line shown.
    const int stage = exp ? exp->protocol().state().stage : 0;
    if (stage != stage_) stage_ = stage, stage_start_ = now, stage_first_ = step;
    if (now - last_ < (tty_ ? std::chrono::milliseconds(250) : std::chrono::milliseconds(10000))) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
    const double rate = elapsed > 0.0 ? static_cast<double>(step - stage_first_) / elapsed : 0.0;
    std::string line;
    if (exp && !exp->protocol().done()) {
      const Protocol& p = exp->protocol();
      const StageDef& st = p.stage();
      line = "stage " + st.name + " (" + to_string(st.kind) + ")";
      if (st.kind == StageKind::kCycle) {
        const double spc = static_cast<double>(p.steps_per_cycle());
        const double cycles_per_min = rate * 60.0 / spc;
        const double left =
            (static_cast<double>(st.cycles) * spc - static_cast<double>(p.stage_steps(w))) / rate;
        line += ", cycle " + std::to_string(p.cycle(w) + 1) + "/" + std::to_string(st.cycles) + ", " +
                (rate > 0.0 ? format("%.3g", cycles_per_min) : std::string("?")) + " cycles/min, " +
                (rate > 0.0 ? clock_time(left) : "?") + " left";
      } else {
        line += ", t = " + format("%.6g", p.stage_time(w)) + " t_s, kinetic energy per grain " +
                format("%.3g", Protocol::ke_per_grain(w)) + " (at rest below " + format("%.3g", st.rest_ke) +
                ")";
      }
      line += ", " + format("%.0f", rate) + " steps/s";
    } else {
      const std::string left = rate > 0.0 ? clock_time(static_cast<double>(total_ - step) / rate) : "?";
      line = "step " + std::to_string(step) + "/" + std::to_string(total_) +
             ", t = " + format("%g", w.time()) + ", " + format("%.0f", rate) + " steps/s, " + left + " left";
    }
    std::fprintf(stderr, "%s%s: %s%s", tty_ ? "\r" : "", name_.c_str(), line.c_str(), tty_ ? "\033[K" : "\n");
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
  int stage_ = -1;
  Clock::time_point stage_start_ = Clock::now();
  std::int64_t stage_first_ = first_;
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
    const OutputDef& out = file_.output;
    csvs_[0] = make_csv("states.csv", out.states_every,
                        "one row per grain and per wall every " + std::to_string(out.states_every) + " steps",
                        kStatesNotes, kStatesHeader, append_states);
    csvs_[1] = make_csv("contacts.csv", out.contacts_every,
                        "one row per active contact every " + std::to_string(out.contacts_every) + " steps",
                        kContactsNotes, kContactsHeader, append_contacts);
    csvs_[1].rows_at_every_output = false;  // a step may have no contact
    csvs_[2] = make_csv("series.csv", out.series_every,
                        "the experiment's readings every " + std::to_string(out.series_every) + " steps", "",
                        kSeriesHeader, nullptr);
    csvs_[3] =
        make_csv("cycles.csv", out.cycles ? 1 : 0, "one row per load cycle", "", kCyclesHeader, nullptr);
    csvs_[4] = make_csv("cycle_contacts.csv", out.cycle_contacts ? 1 : 0, "every contact at each cycle's end",
                        "", kCycleContactsHeader, nullptr);
    csvs_[5] =
        make_csv("tracked.csv", out.track.empty() && out.track_auto == 0 ? 0 : 1,
                 "tracked contacts, " + std::to_string(out.track_samples_per_cycle) + " samples a cycle", "",
                 kTrackedHeader, nullptr);
    csvs_[6] = make_csv("cycle_grains.csv", out.cycle_contacts ? 1 : 0, "every grain at each cycle's end", "",
                        kCycleGrainsHeader, nullptr);
    csvs_[7] = make_csv("frames.csv", out.frames() ? 1 : 0, "one row per frame of frames/frame_%06d.png", "",
                        kFramesHeader, nullptr);
    for (std::size_t k = 2; k < csvs_.size(); ++k) csvs_[k].rows_at_every_output = false;
    if (o_.cycles > 0 && !file_.protocol)
      throw UsageError("--cycles: " + o_.scene + " has no [protocol] stages");
    if (file_.protocol && o_.cycles > 0) {
      for (StageDef& st : file_.protocol->stages)
        if (st.kind == StageKind::kCycle) st.cycles = o_.cycles;
      const int cycles = cycle_count(*file_.protocol);
      // Fewer cycles than the automatic choice of tracked contacts looks at: it looks at them all.
      OutputDef& out = file_.output;
      if (out.track_auto > 0 && out.track_select_cycles > cycles) {
        std::fprintf(
            stderr,
            "ratchet run: warning: --cycles %d is fewer than the scene's track_select_cycles = %d: the "
            "tracked contacts are chosen after cycle %d\n",
            cycles, out.track_select_cycles, cycles);
        out.track_select_cycles = cycles;
      }
    }
    if (file_.protocol) {
      Result<Protocol> p = Protocol::create(*file_.protocol, file_.scene);
      if (!p) throw UsageError(o_.scene + ": " + p.error());
      exp_.emplace(file_, std::move(p).value());
      world_.record_ended_contacts(true);  // before the first step, fresh or resumed (Experiment::after_step)
    }
    if (!exp_ && !o_.stop_after_stage.empty())
      throw UsageError("--stop-after-stage: " + o_.scene + " has no [protocol] stages");
    if (!exp_ && !o_.start_from.empty())
      throw UsageError("--start-from: " + o_.scene + " has no [protocol] stages");
    if (exp_ && !o_.stop_after_stage.empty() && exp_->protocol().find_stage(o_.stop_after_stage) < 0)
      throw UsageError("--stop-after-stage: " + o_.scene + " has no stage '" + o_.stop_after_stage + "'");
  }

  /// A run stopped by an error other than a numerical failure (a file it cannot write, a
  /// measurement it cannot take) says so in run.json too, once this invocation has written it;
  /// the error itself goes on to the caller's one line. It can be resumed from its checkpoint.
  int start() {
    std::error_code ec;
    const bool existed = fs::exists(dir_, ec);
    lock_directory();
    try {
      return o_.resume ? resume() : fresh();
    } catch (const std::exception& e) {
      if (json_written_) {
        try {
          write_json("failed: " + one_line(e.what()));
        } catch (const std::exception&) {  // the first error is the one to report
        }
      } else if (!existed) {
        // Refused before anything was written (a bad --start-from, say): the directory this
        // invocation made for its lock goes again, if it holds nothing else.
        fs::remove(dir_ / ".lock", ec);
        fs::remove(dir_, ec);  // (fails, harmlessly, when not empty)
      }
      throw;
    }
  }

 private:
  bool finished() const {
    if (!exp_) return world_.step_count() >= file_.steps;
    if (exp_->protocol().done()) return true;
    return !o_.stop_after_stage.empty() && exp_->last_completed_stage() == o_.stop_after_stage &&
           stopped_at_stage_;
  }

  int fresh() {
    if (!o_.start_from.empty()) start_from_checkpoint();
    keep_earlier_run();
    // Nothing of an earlier run in this directory may be taken for part of this one.
    io::ensure_directory(dir_);
    std::error_code ec;
    for (const std::string& name : run_files()) fs::remove(dir_ / name, ec);
    for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec))
      if (is_stage_checkpoint(e.path().filename().string())) fs::remove(e.path(), ec);
    RunFrames::remove_from(RunFrames::directory(dir_), 0);
    remove_temporaries();
    write_json("running");
    for (Csv& c : csvs_) {
      if (c.every <= 0) continue;
      io::write_atomic(partial(c), c.header);
      c.file = std::make_unique<io::AppendFile>(partial(c));
    }
    first_step_ = world_.step_count();
    if (file_.output.frames()) frames_ = std::make_unique<RunFrames>(file_.output, world_, dir_, 0);
    if (exp_) {
      rows_exp_.clear();
      exp_->start(world_, rows_exp_);
    }
    if (frames_ && frames_->due(world_, exp_ ? &*exp_ : nullptr))
      frames_->push(world_, exp_ ? &*exp_ : nullptr, frame_rows_);
    write_rows();
    checkpoint();
    return advance();
  }

  /// One run at a time in a directory: DIR/.lock, locked (flock) for as long as this process
  /// lives, so that a second run into a directory whose run is still going is refused rather than
  /// moving that run's files away under it (the kernel drops the lock when the process ends,
  /// however it ends).
  void lock_directory() {
    std::error_code ec;
    if (o_.resume && !fs::is_directory(dir_, ec)) return;  // nothing to resume: resume() says so
    io::ensure_directory(dir_);
    const fs::path lock = dir_ / ".lock";
    lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd_ < 0) throw std::runtime_error(lock.string() + ": cannot open: " + std::strerror(errno));
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0)
      throw UsageError(dir_.string() + ": another ratchet run is writing this directory now");
  }

  /// A directory that holds a run (its run.json) is not overwritten by a fresh one: what the run
  /// and the commands that read it wrote there (run.json, the CSVs, the checkpoints, frames/,
  /// figures/, an mp4, temporaries) moves to DIR/backup-N, N the first free number, and stderr
  /// says so. Anything else (a scene file beside them, say) stays. (--start-from has read its
  /// checkpoint already.)
  void keep_earlier_run() const {
    std::error_code ec;
    if (!fs::exists(dir_ / kRunJson, ec)) return;
    auto ends = [](const std::string& s, const std::string& tail) {
      return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
    };
    auto of_the_run = [&](const std::string& f) {
      return f == kRunJson || f == "frames" || f == "figures" || ends(f, ".bin") || ends(f, ".csv") ||
             ends(f, ".csv.partial") || ends(f, ".mp4") || f.find(".tmp.") != std::string::npos;
    };
    std::vector<fs::path> move;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_))
      if (of_the_run(e.path().filename().string())) move.push_back(e.path());
    int n = 1;
    while (fs::exists(dir_ / ("backup-" + std::to_string(n)))) ++n;
    const fs::path to = dir_ / ("backup-" + std::to_string(n));
    fs::create_directory(to);
    for (const fs::path& p : move) fs::rename(p, to / p.filename());
    std::fprintf(stderr, "ratchet: %s held an earlier run; it is kept in %s\n", dir_.c_str(), to.c_str());
  }

  /// --start-from: the World and the measurement state of another run's stage checkpoint; the
  /// protocol continues with the stage after the one the checkpoint ended.
  void start_from_checkpoint() {
    std::error_code ec;
    if (!fs::is_regular_file(o_.start_from, ec))
      throw UsageError("--start-from: " + o_.start_from + ": no such checkpoint file");
    const std::string bytes = io::read_file(o_.start_from);
    const Unpacked u = unpack_checkpoint(bytes, o_.start_from, true);
    const auto restored = world_.restore_state(u.world);
    if (!restored) throw UsageError(o_.start_from + ": " + restored.error());
    const auto r = exp_->restore(u.experiment, world_);
    if (!r) throw UsageError(o_.start_from + ": " + r.error());
    if (exp_->last_completed_stage().empty())
      throw UsageError(o_.start_from + ": not taken at the end of a stage (use a stage-<name>.bin)");
    const std::string after = exp_->last_completed_stage();
    const Protocol& pr = exp_->protocol();
    // A stage checkpoint is taken as its stage ends, before a step of the next; a checkpoint from
    // inside a stage (checkpoint.bin, a health check's checkpoint-last-good.bin) would start that
    // stage again from its beginning, at a state in the middle of it.
    if (const std::int64_t into = pr.stage_steps(world_);
        into != 0 || pr.state().stage != pr.find_stage(after) + 1)
      throw UsageError(o_.start_from + ": taken " + std::to_string(into) + " steps into stage '" +
                       (pr.done() ? std::string("(none)") : pr.stage().name) +
                       "', not at the end of a stage (use a stage-<name>.bin)");
    if (pr.find_stage(after) + 1 >= static_cast<int>(pr.def().stages.size()))
      throw UsageError(o_.start_from + ": taken after the last stage ('" + after +
                       "'): nothing is left to run");
    if (!o_.stop_after_stage.empty() && pr.find_stage(o_.stop_after_stage) <= pr.find_stage(after))
      throw UsageError("--stop-after-stage " + o_.stop_after_stage + ": that stage is already done in " +
                       o_.start_from + " (taken after stage '" + after + "')");
    const auto c = exp_->continue_after(after, world_);
    if (!c) throw UsageError(o_.start_from + ": " + c.error());
    started_from_ = o_.start_from + " (after stage '" + exp_->last_completed_stage() + "', step " +
                    std::to_string(world_.step_count()) + ")";
    std::printf("starting from %s\n", started_from_.c_str());
  }

  int resume() {
    const fs::path json_path = dir_ / kRunJson, cp_path = dir_ / kCheckpoint;
    if (!fs::exists(cp_path))
      throw UsageError(dir_.string() + ": no " + kCheckpoint + " to resume from (run without --resume)");
    if (!fs::exists(json_path))
      throw UsageError(dir_.string() + ": no " + kRunJson + " beside " + kCheckpoint);
    const std::string json = io::read_file(json_path);
    // run.json is written whole (temporary name, then rename) and ends with its scene text: one
    // without its closing brace was cut or edited, and says nothing reliable about the run.
    const std::size_t close = json.find_last_not_of(" \n\r\t");
    if (json_field(json, "scene_text").empty() || close == std::string::npos || json[close] != '}')
      throw UsageError(json_path.string() + ": damaged (cut short or edited): cannot resume from it");
    if (json_field(json, "scene_text") != json_string(file_.text))
      throw UsageError(dir_.string() + ": " + o_.scene + " is not the scene this run was started from (" +
                       kRunJson + " holds another text)");
    if (exp_ && json_field(json, "cycles_override") !=
                    (o_.cycles > 0 ? std::to_string(o_.cycles) : std::string("null")))
      throw UsageError(dir_.string() +
                       ": resume with the --cycles this run was started with (run.json: cycles_override " +
                       json_field(json, "cycles_override") + ")");
    const std::string bytes = io::read_file(cp_path);
    const Unpacked u = unpack_checkpoint(bytes, cp_path.string(), exp_.has_value());
    // The World's own hash covers the model and the grains only (--start-from takes a checkpoint of
    // another run of them): the run section says whether it is this run's.
    if (u.run && u.run->protocol_hash != protocol_hash())
      throw UsageError(cp_path.string() +
                       ": a checkpoint of another run of these grains (its protocol or --cycles differ): not "
                       "this run's to resume");
    const auto restored = world_.restore_state(u.world);
    if (!restored) throw UsageError(cp_path.string() + ": " + restored.error());
    if (exp_) {
      const auto r = exp_->restore(u.experiment, world_);
      if (!r) throw UsageError(cp_path.string() + ": " + r.error());
      started_from_ = json_field(json, "started_from");
      if (started_from_ == "null")
        started_from_.clear();
      else if (started_from_.size() >= 2)
        started_from_ = started_from_.substr(1, started_from_.size() - 2);
      const std::string first = json_field(json, "first_step");
      if (!first.empty() && first != "null") first_step_ = std::strtoll(first.c_str(), nullptr, 10);
    }
    const std::int64_t step = world_.step_count();
    if (!exp_ && step > file_.steps)
      throw UsageError(cp_path.string() + ": checkpoint at step " + std::to_string(step) +
                       ", past the scene's " + std::to_string(file_.steps) + " steps");
    resumed_from_ = checkpoint_step_ = step;
    if (exp_) stage_log_ = stage_log_until(json_field(json, "stages_done"), step);
    stopped_at_stage_ = json_field(json, "status") == "\"stopped after stage\"";
    if (json_field(json, "status") == "\"completed\"" &&
        (exp_ ? exp_->protocol().done() : step == file_.steps)) {
      std::printf("%s: the run is already complete (%lld steps, state hash %s); nothing to do\n",
                  dir_.c_str(), static_cast<long long>(step), hex(world_.state_hash()).c_str());
      return 0;
    }
    for (Csv& c : csvs_) {
      if (c.every <= 0) continue;
      const fs::path source = fs::exists(partial(c)) ? partial(c) : dir_ / c.name;
      if (!fs::exists(source)) throw UsageError(dir_.string() + ": " + c.name + " is missing");
      std::int64_t last_row = -1;
      std::string text = io::read_file(source);
      // The table as it was at the checkpoint (its size then, from the run section); then no row
      // may be past the checkpoint's step.
      // (A table shorter than that, or not cut at a line there, is damaged: refused below, after the
      // checks that say what is wrong with its rows.)
      const bool sized = u.run && &c != &csvs_[7];
      const std::uint64_t at = sized ? u.run->table_bytes[static_cast<std::size_t>(&c - csvs_.data())] : 0;
      const bool fits = !sized || (text.size() >= at && (at == 0 || text[at - 1] == '\n'));
      if (sized && fits) text.resize(at);
      const std::string kept = rows_through(text, step, last_row);
      const bool complete = !c.rows_at_every_output || last_row == step - step % c.every;
      if (&c == &csvs_[7] && !kept.starts_with(c.header) &&
          kept.find("\nstep,frame,t,stage,cycle,t_over_t0,sigma1_over_p0,gamma,phi\n") != std::string::npos)
        throw UsageError(source.string() +
                         ": written by an earlier version (without the frames' bounds): its frames cannot be "
                         "resumed; run the scene afresh");
      if (!kept.starts_with(c.header) || !complete)
        throw UsageError(source.string() + ": does not hold this scene's rows up to the checkpoint's step " +
                         std::to_string(step));
      if (&c == &csvs_[2] || &c == &csvs_[3]) check_experiment_rows(c, kept, source, step);
      if (!fits || (sized && kept.size() != text.size()))
        throw UsageError(source.string() + ": not the table it was at the checkpoint's step " +
                         std::to_string(step) + " (" + std::to_string(at) +
                         " bytes then; damaged or edited)");
      io::write_atomic(partial(c), kept);
      c.file = std::make_unique<io::AppendFile>(partial(c));
      if (&c == &csvs_[7]) resume_frames(kept, step);
    }
    std::error_code ec;
    fs::remove(dir_ / kLastGood, ec);
    fs::remove(dir_ / kLastGoodStates, ec);
    fs::remove(dir_ / kLastGoodContacts, ec);
    remove_temporaries();
    // A resumed run goes on past the stage it stopped after, unless that is the stage to stop after
    // again: then it ends as it is (run.json says so again); a stage before it is refused, as
    // --start-from refuses it.
    stopped_at_stage_ = false;
    if (exp_ && !o_.stop_after_stage.empty()) {
      const std::string done = exp_->last_completed_stage();
      const Protocol& pr = exp_->protocol();
      if (!done.empty() && pr.find_stage(o_.stop_after_stage) <= pr.find_stage(done)) {
        if (done != o_.stop_after_stage || pr.stage_steps(world_) != 0)
          throw UsageError("--stop-after-stage " + o_.stop_after_stage + ": that stage is already done in " +
                           dir_.string() + " (its checkpoint is at step " + std::to_string(step) +
                           ", after stage '" + done + "')");
        std::printf("%s: stopped after stage '%s' already (step %lld); nothing to run\n", dir_.c_str(),
                    done.c_str(), static_cast<long long>(step));
        stopped_at_stage_ = true;  // advance() runs no step and writes the run's end again
      }
    }
    return advance();
  }

  /// The rows of series.csv (one every series_every steps from the run's first step) and of
  /// cycles.csv (N = 0, 1, … of each cycling stage, up to the cycles done) that a run stopped at
  /// `step` must have written: a table with rows missing (cut short, or edited) is refused rather
  /// than continued with a gap.
  void check_experiment_rows(const Csv& c, const std::string& kept, const fs::path& source,
                             std::int64_t step) {
    std::vector<std::pair<std::int64_t, std::int64_t>> rows;  // (step, second field)
    std::size_t at = 0;
    while (at < kept.size()) {
      const std::size_t end = kept.find('\n', at);
      const std::string line = kept.substr(at, end == std::string::npos ? std::string::npos : end - at);
      at = end == std::string::npos ? kept.size() : end + 1;
      if (line.empty() || line[0] < '0' || line[0] > '9') continue;  // comments, the header
      const std::size_t comma = line.find(',');
      rows.emplace_back(std::strtoll(line.c_str(), nullptr, 10),
                        comma == std::string::npos ? 0 : std::strtoll(line.c_str() + comma + 1, nullptr, 10));
    }
    const auto refuse = [&](const std::string& why) {
      throw UsageError(source.string() + ": " + why + " (damaged or edited: cannot resume from it)");
    };
    if (&c == &csvs_[2]) {  // series.csv: steps first_step, …, a multiple of every apart
      const std::int64_t every = c.every, first = (first_step_ + every - 1) / every * every;
      const std::int64_t want = step < first ? 0 : (step - first) / every + 1;
      if (static_cast<std::int64_t>(rows.size()) != want)
        refuse(std::to_string(rows.size()) + " rows where a run at step " + std::to_string(step) +
               " writes " + std::to_string(want));
      for (std::size_t k = 0; k < rows.size(); ++k)
        if (rows[k].first != first + static_cast<std::int64_t>(k) * every)
          refuse("a row at step " + std::to_string(rows[k].first) + " where step " +
                 std::to_string(first + static_cast<std::int64_t>(k) * every) + " was due");
      return;
    }
    // cycles.csv: N counts up from 0 in each cycling stage, and ends at the cycles done.
    for (std::size_t k = 0; k < rows.size(); ++k)
      if (rows[k].second != 0 && (k == 0 || rows[k].second != rows[k - 1].second + 1))
        refuse("cycle " + std::to_string(rows[k].second) + " after " +
               (k == 0 ? std::string("no row") : "cycle " + std::to_string(rows[k - 1].second)));
    if (exp_->cycling() && exp_->protocol().stage_steps(world_) > 0 &&
        (rows.empty() || rows.back().second != exp_->protocol().cycle(world_)))
      refuse("its last row is " +
             (rows.empty() ? std::string("none") : "cycle " + std::to_string(rows.back().second)) +
             ", the checkpoint's cycle " + std::to_string(exp_->protocol().cycle(world_)));
  }

  /// The frames of a resumed run: numbered on from the rows frames.csv keeps (`kept`, cut at the
  /// checkpoint's step); the frames numbered beyond them (steps after the checkpoint) are removed
  /// and will be drawn again.
  void resume_frames(const std::string& kept, std::int64_t step) {
    int count = 0;
    long last = -1;
    for (std::size_t at = 0; at < kept.size();) {
      const std::size_t end = kept.find('\n', at);
      if (kept[at] >= '0' && kept[at] <= '9') {
        const char* comma = std::strchr(kept.c_str() + at, ',');
        last = comma ? std::strtol(comma + 1, nullptr, 10) : -1;
        ++count;
      }
      at = end == std::string::npos ? kept.size() : end + 1;
    }
    const fs::path frames = RunFrames::directory(dir_);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", count - 1);
    if (last != count - 1 || (count > 0 && !fs::exists(frames / name)))
      throw UsageError(frames.string() + ": does not hold the " + std::to_string(count) +
                       " frames frames.csv lists up to the checkpoint's step " + std::to_string(step));
    RunFrames::remove_from(frames, count);
    frames_ = std::make_unique<RunFrames>(file_.output, world_, dir_, count, RunFrames::camera_of(kept));
  }

  /// Steps to the end, writing rows and checkpoints on the way.
  int advance() {
    Progress progress(one_line(file_.scene.name), world_.step_count(), file_.steps);
    progress_ = &progress;
    // The steps in one World::advance, whose threads stay together across them: after each, the
    // lambda does the work between steps (rows, frames, checkpoints, the protocol's events and its
    // next loads) on this thread. `ended`: the run stops early (its exit code).
    std::optional<int> ended;
    auto after_step = [&]() -> bool {
      const std::int64_t step = world_.step_count();
      bool want_checkpoint = step % o_.checkpoint_every == 0;
      // A frame of this step's state: a cycle's frame before the protocol's events (it belongs to
      // the cycle that ran), the others after them.
      bool framed = false;
      if (frames_ && frames_->due_in_cycle(world_, exp_ ? &*exp_ : nullptr)) {
        frames_->push(world_, &*exp_, frame_rows_);
        framed = true;
      }
      if (exp_) {
        rows_exp_.clear();
        const ProtocolEvents ev = exp_->after_step(world_, rows_exp_);
        if (ev.failed) {
          progress.clear();
          ended = failed(progress.elapsed(),
                         "step " + std::to_string(step) + ": " + exp_->protocol().failure(), step);
          return false;
        }
        if (exp_->cycling()) want_checkpoint = false;  // while cycling: at cycle ends only
        if (ev.cycle_end && ev.cycles_done % file_.checkpoint_cycles == 0) want_checkpoint = true;
        if (ev.stage_done) {
          progress.clear();
          report_stage(ev);
          want_checkpoint = true;
          if (exp_->last_completed_stage() == o_.stop_after_stage) stopped_at_stage_ = true;
        }
        want_checkpoint = want_checkpoint && exp_->can_checkpoint();
      }
      if (frames_ && !framed && frames_->due(world_, exp_ ? &*exp_ : nullptr))
        frames_->push(world_, exp_ ? &*exp_ : nullptr, frame_rows_);
      write_rows();
      if (exp_ && rows_exp_stage_done_ && exp_->can_checkpoint()) {
        // stage-<name>.bin: where a later run can start from (--start-from).
        write_checkpoint(("stage-" + exp_->last_completed_stage() + ".bin").c_str(), exp_state_bytes());
        rows_exp_stage_done_ = false;
      }
      if (want_checkpoint && !finished()) {
        wall_seconds_ = progress.elapsed();
        checkpoint();
      }
      if (step == o_.stop_after && !finished()) {
        progress.clear();
        std::printf("stopped after step %lld, as if killed (--stop-after)\n", static_cast<long long>(step));
        ended = 0;
        return false;
      }
      progress.tick(world_, exp_ ? &*exp_ : nullptr);
      if (finished()) return false;
      if (exp_) exp_->protocol().prepare(world_);
      return true;
    };
    if (!finished()) {
      if (exp_) exp_->protocol().prepare(world_);
      if (!world_.advance(std::numeric_limits<std::int64_t>::max(), after_step)) {
        progress.clear();
        return failed(progress.elapsed(), world_.failure()->message, world_.failure()->step);
      }
      if (ended) return *ended;
    }
    progress.clear();
    progress_ = nullptr;
    if (frames_) frames_->finish();
    wall_seconds_ = progress.elapsed();
    for (Csv& c : csvs_)
      if (c.file) c.file->finish(dir_ / c.name), c.file.reset();
    // run.json first, as in checkpoint().
    const std::string bytes = exp_state_bytes();
    checkpoint_step_ = world_.step_count();
    write_json(exp_ && !exp_->protocol().done() ? "stopped after stage" : "completed");
    write_checkpoint(kCheckpoint, bytes);
    summary();
    return 0;
  }

  void report_stage(const ProtocolEvents& ev) {
    const StageDef& st = exp_->protocol().def().stages[static_cast<std::size_t>(ev.completed_stage)];
    rows_exp_stage_done_ = true;
    std::string line = "stage " + st.name + " (" + to_string(st.kind) + ") done at step " +
                       std::to_string(world_.step_count()) + ", t = " + format("%.6g", world_.time()) +
                       " t_s";
    if (st.kind == StageKind::kCycle) {
      line += ": " + std::to_string(st.cycles) + " cycles, gamma = " + format("%.6g", exp_->last_gamma()) +
              ", phi = " + format("%.6g", exp_->last_phi());
    } else {
      line += ": kinetic energy per grain " + format("%.3g", Protocol::ke_per_grain(world_)) +
              " k_n l^2 (limit " + format("%.3g", st.rest_ke) + ")";
      const double p0 = exp_->protocol().def().p0;
      line += ", wall stresses/p0";
      for (int k = 0; k < kWallCount; ++k)
        if (world_.has_wall(static_cast<WallSide>(k)))
          line += std::string(" ") + to_string(static_cast<WallSide>(k)) + " " +
                  format("%.4f", Protocol::wall_stress(world_, static_cast<WallSide>(k)) / p0);
    }
    const double wall = progress_ ? progress_->elapsed() : 0.0;
    line += " [" + format("%.1f", wall - stage_wall_start_) + " s]";
    stage_wall_start_ = wall;
    stage_log_ += (stage_log_.empty() ? "" : ", ") + json_string(line);
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  }

  bool json_written_ = false;  ///< run.json written by this invocation (start)
  int lock_fd_ = -1;           ///< DIR/.lock, held until the process ends (lock_directory)
  std::vector<std::uint8_t> exp_state_vec_;
  std::string exp_state_bytes() {
    const std::vector<std::uint8_t> w = world_.save_state();
    if (!exp_) return pack_checkpoint(w, nullptr);
    exp_state_vec_ = exp_->save();
    return pack_checkpoint(w, &exp_state_vec_, run_section());
  }
  /// FNV-1a of the protocol as this run runs it (--cycles applied): p0, then each stage's fields.
  std::uint64_t protocol_hash() const {
    if (!exp_) return 0;
    std::string bytes;
    const auto put = [&bytes](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
    const ProtocolDef& pr = exp_->protocol().def();
    put(pr.p0);
    for (const StageDef& st : pr.stages) {
      put(st.name.size());
      bytes += st.name;
      put(st.kind), put(st.gravity), put(st.rest_ke), put(st.stress_tolerance), put(st.hold);
      put(st.max_duration), put(st.check_every), put(st.cycles), put(st.t0), put(st.amplitude), put(st.phase);
    }
    return fnv1a(bytes);
  }
  /// This run's RunSection now: each table's bytes so far (its AppendFile's, or the finished
  /// file's).
  RunSection run_section() const {
    RunSection r;
    r.protocol_hash = protocol_hash();
    for (std::size_t k = 0; k + 1 < csvs_.size(); ++k) {  // not frames.csv (RunSection)
      const Csv& c = csvs_[k];
      std::error_code ec;
      if (c.file)
        r.table_bytes[k] = c.file->size();
      else if (c.every > 0 && fs::exists(dir_ / c.name, ec))
        r.table_bytes[k] = fs::file_size(dir_ / c.name, ec);
    }
    return r;
  }

  int failed(double wall_seconds, const std::string& why, std::int64_t at_step) {
    wall_seconds_ = wall_seconds;
    // The frames up to the failure, for a look at what went wrong; an error of theirs is dropped:
    // the run's own failure is the one to report.
    if (frames_) {
      try {
        frames_->finish();
      } catch (const std::exception&) {
      }
    }
    for (Csv& c : csvs_)
      if (c.file) c.file->finish(dir_ / c.name), c.file.reset();
    const bool numerical = world_.failure().has_value();
    if (numerical) {
      const std::vector<std::uint8_t> w = world_.save_last_good_state();
      std::vector<std::uint8_t> e;
      if (exp_) e = exp_->save();
      write_checkpoint(kLastGood, pack_checkpoint(w, exp_ ? &e : nullptr, run_section()));
      // The same state as tables a user can read without the engine: every grain and wall, every
      // contact (the world went back to that state).
      struct Table {
        const char *name, *notes, *columns;
        void (*rows)(const World&, std::string&);
      };
      for (const Table& t : {Table{kLastGoodStates, kStatesNotes, kStatesHeader, append_states},
                             Table{kLastGoodContacts, kContactsNotes, kContactsHeader, append_contacts}}) {
        std::string text = std::string("# ratchet ") + t.name + ": scene \"" + one_line(file_.scene.name) +
                           "\", the last state that passed a health check (step " +
                           std::to_string(world_.step_count()) + "), before the numerical failure at step " +
                           std::to_string(at_step) + " (dt = " + format("%g", file_.scene.dt) + " t_s)\n" +
                           t.notes + t.columns;
        t.rows(world_, text);
        io::write_atomic(dir_ / t.name, text);
      }
    }
    std::string message = why;
    for (char& ch : message)
      if (ch == '\n') ch = ' ';
    write_json("failed: " + message, numerical ? at_step - 1 : at_step);
    std::fprintf(stderr, "ratchet: %s: %s\n", o_.scene.c_str(), message.c_str());
    if (numerical)
      std::printf("stopped at step %lld; wrote %s (state of step %lld; as tables: %s, %s) and %s\n",
                  static_cast<long long>(at_step), (dir_ / kLastGood).c_str(),
                  static_cast<long long>(world_.step_count()), kLastGoodStates, kLastGoodContacts,
                  (dir_ / kRunJson).c_str());
    return 1;
  }

  void write_rows() {
    const std::int64_t step = world_.step_count();
    for (std::size_t k = 0; k < csvs_.size(); ++k) {
      Csv& c = csvs_[k];
      if (!c.file) continue;
      if (c.rows) {
        if (step % c.every != 0) continue;
        rows_.clear();
        c.rows(world_, rows_);
        c.file->append(rows_);
      } else {
        const std::string* rows[] = {&rows_exp_.series,  &rows_exp_.cycles,       &rows_exp_.cycle_contacts,
                                     &rows_exp_.tracked, &rows_exp_.cycle_grains, &frame_rows_};
        if (!rows[k - 2]->empty()) c.file->append(*rows[k - 2]);
      }
    }
    rows_exp_.clear();
    frame_rows_.clear();
  }

  /// The frames pushed so far on disk, the CSVs up to now made durable and published, then
  /// run.json, then checkpoint.bin.
  ///
  /// run.json comes before checkpoint.bin: a run killed between the two resumes from the older
  /// checkpoint with a run.json that lists the stages done up to the newer one, and keeps those up
  /// to its checkpoint's step (stage_log_until). The other way round, a stage that ended at the
  /// newer checkpoint was lost from stages_done: the resumed run starts after it.
  void checkpoint() {
    if (frames_) frames_->wait();
    for (Csv& c : csvs_)
      if (c.file) io::copy_atomic(partial(c), dir_ / c.name, c.file->sync());
    const std::string bytes = exp_state_bytes();
    checkpoint_step_ = world_.step_count();
    write_json("running");
    write_checkpoint(kCheckpoint, bytes);
  }

  void write_checkpoint(const char* name, const std::string& bytes) { io::write_atomic(dir_ / name, bytes); }

  /// run.json, one field a line (resume reads `status` and `scene_text` back with json_field).
  void write_json(const std::string& status, std::optional<std::int64_t> steps_done = std::nullopt) {
    const std::int64_t done = steps_done.value_or(world_.step_count());
    const std::int64_t this_run = done - resumed_from_.value_or(first_step_);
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
    field("seed", file_.seed >= 0 ? std::to_string(file_.seed) : std::string("null"));
    field("threads", std::to_string(world_.threads()));
    field("overlap_path", json_string(overlap_path()));  // results are the same either way (tested)
    field("dt", json_number(file_.scene.dt));
    field("steps_total", exp_ ? std::string("null") : std::to_string(file_.steps));
    field("steps_done", std::to_string(done));
    field("first_step", std::to_string(first_step_));
    field("simulated_time", json_number(static_cast<double>(done) * file_.scene.dt));
    field("checkpoint_step", checkpoint_step_ < 0 ? "null" : std::to_string(checkpoint_step_));
    field("checkpoint_every", std::to_string(o_.checkpoint_every));
    field("resumed_from_step", resumed_from_ ? std::to_string(*resumed_from_) : "null");
    field("started_from", started_from_.empty() ? std::string("null") : json_string(started_from_));
    field("started_utc", json_string(started_utc_));
    field("ended_utc", running ? "null" : json_string(utc_now()));
    field("wall_seconds", format("%.6g", wall_seconds_));
    field("steps_per_second", wall_seconds_ > 0.0
                                  ? format("%.6g", static_cast<double>(this_run) / wall_seconds_)
                                  : std::string("null"));
    if (exp_) {
      const Protocol& pr = exp_->protocol();
      field("p0", json_number(pr.def().p0));
      field("cycles_override", o_.cycles > 0 ? std::to_string(o_.cycles) : std::string("null"));
      field("stage", pr.done() ? std::string("null") : json_string(pr.stage().name));
      field("stages_done", "[" + stage_log_ + "]");
      field("cycles_done", std::to_string(exp_->cycle()));
      double spc = 0.0;
      for (const StageDef& st : pr.def().stages)
        if (st.kind == StageKind::kCycle) spc = 2.0 * st.t0 / file_.scene.dt;
      const double sps = wall_seconds_ > 0.0 ? static_cast<double>(this_run) / wall_seconds_ : 0.0;
      field("wall_seconds_per_cycle",
            spc > 0.0 && sps > 0.0 ? format("%.6g", spc / sps) : std::string("null"));
      std::string ids;
      for (const int i : exp_->strain_ids()) ids += (ids.empty() ? "" : ", ") + std::to_string(i);
      field("strain_set", "{\"grains\": " + std::to_string(exp_->strain_set_size()) +
                              ", \"rattlers_left_out\": " + std::to_string(exp_->rattlers()) +
                              ", \"ids\": [" + ids + "]}");
      field("gamma", json_number(exp_->last_gamma()));
      field("phi", json_number(exp_->last_phi()));
      std::string tracked;
      for (const auto& [i, jj] : exp_->tracked())
        tracked +=
            (tracked.empty() ? "" : ", ") + ("[" + std::to_string(i) + ", " + std::to_string(jj) + "]");
      field("tracked", "[" + tracked + "]");
    }
    field("kinetic_energy", json_number(world_.kinetic_energy()));
    field("contacts", "{\"grain_grain\": " + std::to_string(world_.contact_count()) +
                          ", \"grain_wall\": " + std::to_string(wall_contacts) + "}");
    field("state_hash", json_string(hex(world_.state_hash())));
    field("profile_seconds",
          "{\"predict\": " + format("%.6g", p.predict) + ", \"neighbours\": " + format("%.6g", p.neighbours) +
              ", \"contacts\": " + format("%.6g", p.contacts) + ", \"walls\": " + format("%.6g", p.walls) +
              ", \"integrate\": " + format("%.6g", p.integrate) + ", \"waits\": " + format("%.6g", p.waits) +
              ", \"total\": " + format("%.6g", p.total()) + "}");
    field("profile_counts",
          "{\"steps\": " + std::to_string(p.steps) + ", \"pair_checks\": " + std::to_string(p.pair_checks) +
              ", \"contact_updates\": " + std::to_string(p.contact_updates) + ", \"pairs_apart\": " +
              std::to_string(p.pairs_apart) + ", \"wall_contacts\": " + std::to_string(p.wall_contacts) +
              ", \"rebuilds\": " + std::to_string(p.rebuilds) + "}");
    field("states_every", std::to_string(file_.output.states_every));
    field("contacts_every", std::to_string(file_.output.contacts_every));
    field("series_every", std::to_string(file_.output.series_every));
    if (frames_)
      field("frames", "{\"every\": " + std::to_string(file_.output.frames_every) + ", \"per_cycle\": " +
                          std::to_string(file_.output.frames_per_cycle) + ", \"size\": [" +
                          std::to_string(frames_->width()) + ", " + std::to_string(frames_->height()) +
                          "], \"written\": " + std::to_string(frames_->next_index()) + "}");
    j += "  \"scene_text\": " + json_string(file_.text) + "\n}\n";
    io::write_atomic(dir_ / kRunJson, j);
    json_written_ = true;
  }

  void summary() const {
    int contacts = 0, wall_contacts = 0;
    world_.for_each_contact([&](const ContactView& c) { ++contacts, wall_contacts += c.wall >= 0; });
    const std::int64_t steps = world_.step_count(), this_run = steps - resumed_from_.value_or(first_step_);
    std::printf("%s: %lld steps", one_line(file_.scene.name).c_str(), static_cast<long long>(steps));
    if (resumed_from_)
      std::printf(" (resumed at step %lld)", static_cast<long long>(*resumed_from_));
    else if (first_step_ > 0)
      std::printf(" (started from step %lld)", static_cast<long long>(first_step_));
    std::printf(
        ", t = %s t_s, wall time %s s, %s steps/s, %d thread%s\n", format("%g", world_.time()).c_str(),
        format("%.3g", wall_seconds_).c_str(),
        format("%.0f", wall_seconds_ > 0.0 ? static_cast<double>(this_run) / wall_seconds_ : 0.0).c_str(),
        world_.threads(), world_.threads() == 1 ? "" : "s");
    if (exp_ && exp_->cycle() > 0)
      std::printf("  cycles                %d, gamma_N %s, phi_N %s\n", exp_->cycle(),
                  format("%.6g", exp_->last_gamma()).c_str(), format("%.6g", exp_->last_phi()).c_str());
    std::printf(
        "  final kinetic energy  %s k_n l^2 (grains and stress-controlled walls; %s per grain)\n",
        format("%.6g", world_.kinetic_energy()).c_str(),
        format("%.3g", world_.grain_count() > 0 ? world_.kinetic_energy() / world_.grain_count() : 0.0)
            .c_str());
    std::printf("  final contacts        %d (%d grain-grain, %d grain-wall)\n", contacts,
                contacts - wall_contacts, wall_contacts);
    std::printf("  state hash            %s\n", hex(world_.state_hash()).c_str());
    std::string files;
    for (const Csv& c : csvs_)
      if (c.every > 0) files += c.name + ", ";
    std::printf("  wrote %s/{%s%s, %s}\n", dir_.c_str(), files.c_str(), kRunJson, kCheckpoint);
    if (frames_) {
      const render::SequenceStats st = frames_->stats();
      const double per = st.written > 0 ? 1e3 / st.written : 0.0;
      std::printf(
          "  frames                %d (%d this run, %dx%d) in %s: %s ms drawing, %s ms encoding per frame, "
          "%s s waiting for the queue\n",
          frames_->next_index(), st.written, frames_->width(), frames_->height(),
          RunFrames::directory(dir_).c_str(), format("%.1f", per * st.render_seconds).c_str(),
          format("%.1f", per * st.encode_seconds).c_str(), format("%.2f", st.push_wait_seconds).c_str());
    }
  }

  /// A CSV and its header: a line naming the scene and what it holds, `notes`, the column line.
  Csv make_csv(std::string name, std::int64_t every, const std::string& what, const char* notes,
               const char* columns, void (*rows)(const World&, std::string&)) const {
    std::string header = "# ratchet " + name + ": scene \"" + one_line(file_.scene.name) + "\", " + what +
                         " (dt = " + format("%g", file_.scene.dt) + " t_s)\n" + notes + columns;
    return {std::move(name), every, std::move(header), true, rows, nullptr};
  }

  fs::path partial(const Csv& c) const { return dir_ / (c.name + ".partial"); }

  static bool is_stage_checkpoint(const std::string& name) {
    return name.starts_with("stage-") && name.find(".bin") != std::string::npos;
  }

  /// Every file name a run writes into its directory (stage checkpoints aside).
  std::vector<std::string> run_files() const {
    std::vector<std::string> names = {kCheckpoint, kLastGood, kLastGoodStates, kLastGoodContacts, kRunJson};
    for (const Csv& c : csvs_) names.push_back(c.name), names.push_back(c.name + ".partial");
    return names;
  }

  /// Removes what a killed write_atomic may have left of the run's files.
  void remove_temporaries() const {
    std::error_code ec;
    std::vector<fs::path> stale;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec)) {
      const std::string f = e.path().filename().string();
      if (is_stage_checkpoint(f) && f.find(".tmp.") != std::string::npos) stale.push_back(e.path());
      for (const std::string& name : run_files())
        if (f.starts_with(name + ".tmp.")) stale.push_back(e.path());
    }
    for (const fs::path& p : stale) fs::remove(p, ec);
  }

  const RunOptions& o_;
  SceneFile file_;
  World world_;
  fs::path dir_;
  std::array<Csv, 8> csvs_;  // states, contacts, the Experiment's five tables, frames
  std::optional<Experiment> exp_;
  ExperimentRows rows_exp_;
  std::unique_ptr<RunFrames> frames_;  // after file_ and world_: its Sequence finishes first
  std::string frame_rows_;             // frames.csv rows of this step
  bool rows_exp_stage_done_ = false;
  bool stopped_at_stage_ = false;
  std::string rows_;
  std::string started_utc_ = utc_now();
  std::string started_from_;
  std::string stage_log_;
  double stage_wall_start_ = 0.0;
  Progress* progress_ = nullptr;
  std::optional<std::int64_t> resumed_from_;
  std::int64_t first_step_ = 0;
  std::int64_t checkpoint_step_ = -1;
  double wall_seconds_ = 0.0;
};

int run_scene(RunOptions o) {
  // `ratchet run --resume DIR`: the scene is the one the run was started from, as run.json keeps it.
  SceneFile file;
  std::error_code ec;
  if (o.resume && o.out.empty() && !fs::exists(o.scene, ec))
    throw UsageError(o.scene + ": no such run directory (nor scene file) to resume");
  if (o.resume && o.out.empty() && fs::is_directory(o.scene)) {
    o.out = o.scene;
    const fs::path json_path = fs::path(o.out) / kRunJson;
    if (!fs::exists(json_path)) throw UsageError(o.out + ": not a run directory (no " + kRunJson + ")");
    const std::string json = io::read_file(json_path);
    const std::string text = json_string_field(json, "scene_text");
    o.scene = json_string_field(json, "scene_path");
    if (text.empty() || o.scene.empty())
      throw UsageError(json_path.string() + ": holds no scene_text and scene_path");
    file = parse_scene(text, o.scene);
    // The --cycles it was started with, unless given again (resume() checks that they agree).
    const std::string cycles = json_field(json, "cycles_override");
    if (o.cycles <= 0 && !cycles.empty() && cycles != "null") o.cycles = std::atoi(cycles.c_str());
  } else {
    file = load_scene_file(o.scene);
  }
  auto made = World::create(file.scene);
  if (!made) throw UsageError(file.locate(made.error()));
  World world = std::move(made).value();
  world.set_threads(o.threads);
  warn_if_oversubscribed(o.threads);
  // A time step well above the engine's recommendation may run unstably without tripping a health
  // check (a collision that gains energy, a packing that never settles): said before the first
  // step. The recommendation rests on an upper estimate of the stiffest mode, below the measured
  // limits by 1.2–1.6× on paper_small's samples (seeds 1 and 7: stable at 0.125 and 0.1, not at
  // 0.156 and 0.125, recommended 0.108 and 0.0757): the warning comes above 1.4× it.
  if (const TimeStepAdvice advice = world.time_step_advice(); !(file.scene.dt <= 1.4 * advice.dt)) {
    // (With a recommendation of 0 or a ratio beyond doubles, no ratio: "no time step is stable".)
    const double ratio = file.scene.dt / advice.dt;
    const std::string times = std::isfinite(ratio) ? format("%.3gx", ratio) : std::string("far above");
    const std::string limit =
        advice.dt > 0.0 ? "dt <= " + format("%.3g", advice.dt) : std::string("no dt > 0");
    std::fprintf(
        stderr,
        "ratchet run: warning: dt = %.3g is %s the recommended %s (set by %s): the run may be unstable "
        "(gain energy, never settle) without a health check stopping it\n",
        file.scene.dt, times.c_str(), limit.c_str(), advice.limit.c_str());
  }
  Run run(o, std::move(file), std::move(world));
  return run.start();
}

}  // namespace

void warn_if_oversubscribed(int threads) {
  const int cpus = World::usable_cpus();
  if (threads <= cpus) return;
  std::fprintf(
      stderr,
      "ratchet: warning: --threads %d is more than the %d CPU%s this process may run on: the results "
      "are the same, but the threads take turns on the CPUs and the run is slower than with %d\n",
      threads, cpus, cpus == 1 ? "" : "s", cpus);
}

void add_run_command(CLI::App& app, Runner& run) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* sub =
      app.add_subcommand("run", "Run a scene file and write its states, contacts and checkpoints");
  sub->add_option("scene", opts->scene,
                  "scene file (TOML, see README.md: Scene files); with --resume and no -o, a run directory")
      ->check(CLI::Validator(
          [](std::string& s) { return s.empty() ? std::string("an empty path") : std::string(); }, "SCENE"))
      ->required();
  sub->add_option("-o,--out", opts->out, "run directory (default: out/<scene file stem>)")
      ->check(out_directory());
  sub->add_option("--threads", opts->threads, "threads for the contact loop (results are the same for any)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  CLI::Option* resume = sub->add_flag("--resume", opts->resume,
                                      "continue the run in the run directory from its checkpoint.bin");
  sub->add_option("--checkpoint-every", opts->checkpoint_every, "write checkpoint.bin every this many steps")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62))
      ->capture_default_str();
  sub->add_option("--stop-after-stage", opts->stop_after_stage,
                  "end the run when this protocol stage is done (its stage-<name>.bin is written)");
  // (A resumed run goes on from its own checkpoint: --start-from with it would be dropped.)
  sub->add_option("--start-from", opts->start_from,
                  "start from another run's stage checkpoint (RUN_DIR/stage-<name>.bin) of the same sample: "
                  "the protocol goes on with the stage after <name>")
      ->excludes(resume);
  sub->add_option("--cycles", opts->cycles, "load cycles of the cycling stage, instead of the scene's")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--stop-after", opts->stop_after, "testing aid: stop after this step as if killed")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62))
      ->group("");
  sub->footer(
      "Example: ratchet run assets/scenes/paper.toml -o out/paper --cycles 4\n"
      "Writes the scene's tables (states.csv, contacts.csv; with a [protocol]: series.csv, cycles.csv,\n"
      "cycle_contacts.csv, cycle_grains.csv, tracked.csv; with [output] frames_every or frames_per_cycle:\n"
      "frames/frame_%06d.png and frames.csv), run.json, checkpoint.bin and a stage-<name>.bin at each\n"
      "stage end; a killed run continues with --resume and ends with the same files. Exit codes: 0 done, 1 "
      "the run\n"
      "failed (numerical failure: checkpoint-last-good.bin is written; a stage that did not come to rest; an "
      "I/O\n"
      "error), 2 bad usage or scene.");
  sub->callback([opts, &run] { run = [opts] { return run_scene(*opts); }; });
}

}  // namespace ratchet::app
