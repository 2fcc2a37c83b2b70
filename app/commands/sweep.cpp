// `ratchet sweep`: the paper's grid of samples × amplitudes (issue 4). Each seed's sample is
// prepared once (the stages before cycling, `run --stop-after-stage`), then cycled at every
// amplitude from that stage checkpoint (`run --start-from`), each run a `ratchet run` child process
// of its own directory, up to --jobs at a time. A sweep that is started again skips completed runs
// and resumes interrupted ones. At the end: the ratcheting rate of every run and a table per
// amplitude (rates.csv, rates.md).
//
//   DIR/seed-S/scene.toml, DIR/seed-S/prepare/                   the prepared sample
//   DIR/seed-S/amp-A/scene.toml, DIR/seed-S/amp-A/{cycles.csv,…}   one cycling run
//
// Rate [choice]: the least-squares slope of γ_N against N over the second half of the cycles
// (N ≥ N_max / 2), where the paper reads its ratcheting rate.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "rundir/run_dir.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

namespace fs = std::filesystem;
using namespace io::text;

struct SweepOptions {
  std::string scene = "assets/scenes/paper.toml";
  std::string out;
  std::vector<std::int64_t> seeds = {1, 2, 3, 4, 5, 6};
  std::vector<double> amplitudes = {0.001, 0.01, 0.1, 0.6};
  std::int64_t cycles = 0;  ///< 0: the scene's
  double t0 = 0.0;          ///< 0: the scene's
  int jobs = 2;
};

struct Job {
  std::string name;  ///< for the log
  fs::path dir;
  std::vector<std::string> args;  ///< after "ratchet"
  int depends_on = -1;            ///< index of a job that must finish first
  pid_t pid = 0;
  bool done = false, failed = false;
};

/// The amplitude as written in names and tables: the shortest %g that reads back as the same
/// double, so that two amplitudes never share a directory.
std::string amp_text(double a) {
  for (int digits = 6;; ++digits) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*g", digits, a);
    const std::string s = buf;
    if (digits == 17 || std::strtod(s.c_str(), nullptr) == a) return s;
  }
}

std::string amp_name(double a) {
  return "amp-" + amp_text(a);
}

/// What a run directory says about itself: "completed", "running" (resumable) or "" (nothing).
std::string run_status(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "run.json", ec)) return "";
  const std::string json = io::read_file(dir / "run.json");
  const std::size_t at = json.find("\n  \"status\": \"");
  if (at == std::string::npos) return "";
  const std::size_t from = at + 14, end = json.find('"', from);
  return json.substr(from, end - from);
}

/// SIGINT or SIGTERM to the sweep: set by the handler, which run_sweep installs while its runs go.
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) {
  g_stop_signal = sig;
}

pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& log) {
  const pid_t parent = ::getpid();
  // SIGINT and SIGTERM held back across the fork: the child sets them to their default action
  // before it lets them through, so that one arriving before the exec ends it (with the sweep's
  // handler it would only set the sweep's flag in this copy of it, and the run would go on).
  sigset_t stops, before;
  sigemptyset(&stops), sigaddset(&stops, SIGINT), sigaddset(&stops, SIGTERM);
  ::sigprocmask(SIG_BLOCK, &stops, &before);
  const pid_t pid = ::fork();
  if (pid != 0) ::sigprocmask(SIG_SETMASK, &before, nullptr);
  if (pid < 0) throw std::runtime_error("sweep: cannot start a process");
  if (pid == 0) {
    ::signal(SIGTERM, SIG_DFL), ::signal(SIGINT, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &before, nullptr);
    // A run ends with its sweep, however the sweep ends (kill -9 too): SIGTERM when the parent goes,
    // which a run takes as a kill (it resumes from its checkpoint). Left running, a run kept its
    // directory locked, and the sweep started again reported it failed. (The parent may be gone
    // before the call: then at once.)
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) std::_Exit(143);
    std::FILE* f = std::fopen(log.c_str(), "a");
    if (f) ::dup2(fileno(f), STDOUT_FILENO), ::dup2(fileno(f), STDERR_FILENO);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    // The log is where the sweep says to look (the sweep has no threads: stdio is safe here).
    std::fprintf(stderr, "ratchet sweep: cannot start %s: %s\n", exe.c_str(), std::strerror(errno));
    std::fflush(stderr);
    std::_Exit(127);
  }
  return pid;
}

/// The rate of a finished run from its cycles.csv (NaN when it has none).
RateReading read_rate(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "cycles.csv", ec)) return {};
  return ratchet_rate(CsvTable::read(dir / "cycles.csv"));
}

int run_sweep(const SweepOptions& o) {
  const fs::path dir = o.out.empty() ? fs::path("out/sweep") : fs::path(o.out);
  const std::string text = read_scene_text(o.scene);  // bad input (exit 2), as for run
  const SceneFile base = parse_scene(text, o.scene);
  if (!base.protocol) throw UsageError(o.scene + ": a sweep needs a scene with [protocol] stages");
  std::string last_prep;  // the stage before the first cycling stage
  for (const StageDef& st : base.protocol->stages) {
    if (st.kind == StageKind::kCycle) break;
    last_prep = st.name;
  }
  if (last_prep.empty())
    throw UsageError(o.scene + ": a sweep needs preparation stages before the cycling stage");
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  // A seed or amplitude given twice would run twice into one directory and count twice.
  for (std::size_t k = 0; k < o.seeds.size(); ++k)
    if (std::find(o.seeds.begin(), o.seeds.begin() + static_cast<std::ptrdiff_t>(k), o.seeds[k]) !=
        o.seeds.begin() + static_cast<std::ptrdiff_t>(k))
      throw UsageError("--seeds: " + std::to_string(o.seeds[k]) + " is given twice");
  for (std::size_t k = 0; k < o.amplitudes.size(); ++k)
    for (std::size_t m = 0; m < k; ++m)
      if (o.amplitudes[m] == o.amplitudes[k])
        throw UsageError("--amplitudes: " + amp_text(o.amplitudes[k]) + " is given twice");

  std::vector<Job> jobs;
  // Each run's scene.toml, written once every run directory is known to hold nothing or a run of
  // that same scene: a sweep started again with another scene, t0 or cycle count would otherwise
  // skip the completed runs and report their old results under the new scene files.
  std::vector<std::pair<fs::path, std::string>> scenes;  // (run directory, its scene.toml's text)
  for (const std::int64_t seed : o.seeds) {
    const fs::path sdir = dir / ("seed-" + std::to_string(seed));
    SceneVariant prep_v;
    prep_v.seed = seed;
    scenes.emplace_back(sdir / "prepare", scene_variant(text, o.scene, prep_v));
    Job prep{"seed " + std::to_string(seed) + " prepare",
             sdir / "prepare",
             {"run", (sdir / "scene.toml").string(), "-o", (sdir / "prepare").string(), "--stop-after-stage",
              last_prep}};
    const int prep_index = static_cast<int>(jobs.size());
    jobs.push_back(prep);
    for (const double a : o.amplitudes) {
      SceneVariant v = prep_v;
      v.amplitude = a;
      if (o.t0 > 0.0) v.t0 = o.t0;
      if (o.cycles > 0) v.cycles = o.cycles;
      const fs::path adir = sdir / amp_name(a);
      scenes.emplace_back(adir, scene_variant(text, o.scene, v));
      Job j{"seed " + std::to_string(seed) + " " + amp_name(a),
            adir,
            {"run", (adir / "scene.toml").string(), "-o", adir.string(), "--start-from",
             (sdir / "prepare" / ("stage-" + last_prep + ".bin")).string()},
            prep_index};
      jobs.push_back(j);
    }
  }
  // The scene file of a prepared sample is its seed directory's, of a cycling run its own.
  auto scene_file = [](const fs::path& run) {
    return run.filename() == "prepare" ? run.parent_path() / "scene.toml" : run / "scene.toml";
  };
  for (const auto& [run, scene_text] : scenes) {
    if (run_status(run).empty()) continue;
    std::error_code ec;
    const fs::path f = scene_file(run);
    if (!fs::exists(f, ec) || io::read_file(f) != scene_text)
      throw UsageError(
          "sweep: " + run.string() +
          " holds a run of another scene (the scene file, --t0 or --cycles changed): remove it, or "
          "sweep into another -o");
  }
  for (const auto& [run, scene_text] : scenes) {
    io::ensure_directory(run.filename() == "prepare" ? run.parent_path() : run);
    io::write_atomic(scene_file(run), scene_text);
  }
  // Restart: completed runs are skipped, interrupted ones resumed.
  int skipped = 0;
  for (Job& j : jobs) {
    const std::string st = run_status(j.dir);
    const bool prep = j.depends_on < 0;
    if (st == "completed" || (prep && st == "stopped after stage")) {
      j.done = true, ++skipped;
    } else if ((st == "running" ||
                (st.starts_with("failed") && !fs::exists(j.dir / "checkpoint-last-good.bin"))) &&
               fs::exists(j.dir / "checkpoint.bin")) {
      // A resumed run continues from its own checkpoint, whatever it started from: an interrupted
      // run, or one stopped by an error that was not numerical (a full disk, say; a numerical
      // failure, which leaves checkpoint-last-good.bin, would only fail again, and starts afresh).
      std::vector<std::string> a = {"run", j.args[1], "-o", j.dir.string(), "--resume"};
      if (prep) a.push_back("--stop-after-stage"), a.push_back(last_prep);
      j.args = a;
    }
  }
  std::printf(
      "sweep: %zu seeds x %zu amplitudes of %s into %s (%zu runs, %d already complete), %d at a time\n",
      o.seeds.size(), o.amplitudes.size(), o.scene.c_str(), dir.c_str(), jobs.size(), skipped, o.jobs);
  std::fflush(stdout);

  // Stopped by SIGINT or SIGTERM: the runs going are stopped the same way (each resumes from its
  // checkpoint when the sweep is started again), none is started, and the sweep waits for them, so
  // that no run goes on writing its directory after the sweep has ended.
  struct sigaction stop {};
  stop.sa_handler = on_stop_signal;  // no SA_RESTART: wait() returns to forward the signal
  sigemptyset(&stop.sa_mask);
  ::sigaction(SIGINT, &stop, nullptr);
  ::sigaction(SIGTERM, &stop, nullptr);
  bool forwarded = false;
  const auto t_start = std::chrono::steady_clock::now();
  int running = 0, failures = 0;
  for (;;) {
    for (Job& j : jobs) {
      if (running >= o.jobs || g_stop_signal != 0) break;
      if (j.done || j.pid != 0) continue;
      if (j.depends_on >= 0 && !jobs[static_cast<std::size_t>(j.depends_on)].done) continue;
      if (j.depends_on >= 0 && jobs[static_cast<std::size_t>(j.depends_on)].failed) {
        j.done = j.failed = true;
        ++failures;
        continue;
      }
      io::ensure_directory(j.dir);
      j.pid = spawn(exe, j.args, j.dir.parent_path() / (j.dir.filename().string() + ".log"));
      ++running;
    }
    if (running == 0) break;
    auto forward = [&] {
      if (g_stop_signal == 0 || forwarded) return;
      for (const Job& j : jobs)
        if (j.pid > 0) ::kill(j.pid, g_stop_signal);
      forwarded = true;
    };
    forward();
    int status = 0;
    const pid_t pid = ::wait(&status);
    forward();
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) break;
    for (Job& j : jobs) {
      if (j.pid != pid) continue;
      j.pid = 0, j.done = true, --running;
      j.failed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
      const bool stopped = forwarded && WIFSIGNALED(status);
      failures += j.failed && !stopped;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      int finished = 0;
      for (const Job& k : jobs) finished += k.done;
      std::printf(
          "[%s] %s %s (%d/%zu done)%s\n", clock_time(s).c_str(), j.name.c_str(),
          stopped ? "stopped" : (j.failed ? "FAILED" : "done"), finished, jobs.size(),
          j.failed && !stopped
              ? (" see " + (j.dir.parent_path() / (j.dir.filename().string() + ".log")).string()).c_str()
              : "");
      std::fflush(stdout);
    }
  }

  if (g_stop_signal != 0) {
    std::fprintf(stderr, "ratchet: sweep: stopped by %s; started again, it resumes the runs\n",
                 g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
    return 128 + g_stop_signal;
  }
  // The rate table.
  std::string csv = "# ratchet sweep of " + o.scene +
                    ": ratcheting rate = slope of gamma_N over N >= N_max/2; a run that did not complete "
                    "(status) has no rate and is left out of the means\n"
                    "amplitude,seed,cycles,rate,gamma_N,phi_0,phi_N,status\n";
  std::string md =
      "| Δσ/p0 | samples | cycles | rate Δγ/ΔN (mean ± sd) | γ_N (mean) | Φ0 (mean) | Φ_N (mean) |\n"
      "|---|---|---|---|---|---|---|\n";
  std::printf("\n%-10s %7s %7s %24s %12s %9s %9s\n", "dsigma/p0", "samples", "cycles", "rate (mean +- sd)",
              "gamma_N", "phi_0", "phi_N");
  bool too_short = false;        // a run of one cycle: no rate
  std::set<std::int64_t> tiled;  // seeds whose prepared sample packed back into its tessellation
  int unfinished = 0;            // runs that did not complete: in the table, not in the means
  for (const double a : o.amplitudes) {
    std::vector<RateReading> rs;
    for (const std::int64_t seed : o.seeds) {
      const fs::path run = dir / ("seed-" + std::to_string(seed)) / amp_name(a);
      RateReading r = read_rate(run);
      const std::string status = run_status(run);
      if (status != "completed") {
        // A run that failed or was stopped part-way: its tables end where it did, and a rate over
        // them is not the rate of the grid's cycles.
        ++unfinished;
        csv += amp_text(a) + "," + std::to_string(seed) + "," + std::to_string(r.cycles) +
               ",nan,nan,nan,nan," +
               (status.empty()                 ? std::string("not run")
                : status.starts_with("failed") ? std::string("failed")
                                               : status) +
               "\n";  // the words of run.json's status, without a failure's message (its commas)
        continue;
      }
      csv += amp_text(a) + "," + std::to_string(seed) + "," + std::to_string(r.cycles) + "," + g17(r.rate) +
             "," + g17(r.gamma) + "," + g17(r.phi0) + "," + g17(r.phi) + ",completed\n";
      if (r.cycles > 0) rs.push_back(r);
      too_short = too_short || r.cycles == 1;
      if (r.cycles > 0 && r.phi0 > kTiled) tiled.insert(seed);
    }
    // The samples are the runs that cycled; the rate is over those that have one (it needs two
    // cycles in the second half of the run's: N >= 2).
    double mean = 0, sd = 0, g = 0, p0 = 0, p = 0;
    int rated = 0;
    for (const RateReading& r : rs) {
      g += r.gamma, p0 += r.phi0, p += r.phi;
      if (std::isfinite(r.rate)) mean += r.rate, ++rated;
    }
    const double n = static_cast<double>(rs.size());
    if (n > 0) g /= n, p0 /= n, p /= n;
    if (rated > 0) mean /= rated;
    for (const RateReading& r : rs)
      if (std::isfinite(r.rate)) sd += (r.rate - mean) * (r.rate - mean);
    sd = rated > 1 ? std::sqrt(sd / (rated - 1)) : 0.0;
    // The runs' cycles: one number when they agree.
    int lo = 0, hi = 0;
    for (const RateReading& r : rs) lo = lo ? std::min(lo, r.cycles) : r.cycles, hi = std::max(hi, r.cycles);
    const std::string cycles = lo == hi ? std::to_string(hi) : std::to_string(lo) + "-" + std::to_string(hi);
    // One sample has no standard deviation (n − 1 = 0).
    const std::string spread = rated > 1 ? format("%.1e", sd) : std::string("(n = 1)");
    const std::string rate = rated == 0 ? "-" : format("%.3e", mean) + (rated > 1 ? " +- " : " ") + spread;
    std::printf("%-10s %7zu %7s %24s %12s %9s %9s\n", amp_text(a).c_str(), rs.size(), cycles.c_str(),
                rate.c_str(), rs.empty() ? "-" : format("%.4e", g).c_str(),
                rs.empty() ? "-" : format("%.4f", p0).c_str(), rs.empty() ? "-" : format("%.4f", p).c_str());
    md += "| " + amp_text(a) + " | " + std::to_string(rs.size()) + " | " + cycles + " | " +
          (rated == 0 ? "-" : format("%.2e", mean) + (rated > 1 ? " ± " : " ") + spread) + " | " +
          (rs.empty() ? "-" : format("%.3e", g)) + " | " + (rs.empty() ? "-" : format("%.4f", p0)) + " | " +
          (rs.empty() ? "-" : format("%.4f", p)) + " |\n";
  }
  if (too_short) std::printf("(rate -: a run of one cycle has no rate, which needs two: N >= 2)\n");
  if (unfinished > 0)
    std::printf("(%d run%s did not complete: in rates.csv with %s status, not in the means)\n", unfinished,
                unfinished == 1 ? "" : "s", unfinished == 1 ? "its" : "their");
  for (const std::int64_t seed : tiled)
    std::printf(
        "(seed %lld: Phi_0 above %.2f: its grains fitted back into their tessellation while prepared, "
        "a packing without the voids of a disordered one (README, Preparation); its rates are in the "
        "means)\n",
        static_cast<long long>(seed), kTiled);
  io::write_atomic(dir / "rates.csv", csv);
  io::write_atomic(dir / "rates.md", md);
  std::printf("\nwrote %s and %s\n", (dir / "rates.csv").c_str(), (dir / "rates.md").c_str());
  if (failures > 0) {
    std::fprintf(stderr, "ratchet: sweep: %d run%s failed (their .log files say why)\n", failures,
                 failures == 1 ? "" : "s");
    return 1;
  }
  return 0;
}

/// A comma-separated list option read into `target` item by item with `read(item, value)`, which
/// returns why an item is refused ("" when it is read); an empty item is refused as such.
template <class T, class Read>
void add_list_option(CLI::App* sub, const std::string& name, std::vector<T>& target, const std::string& help,
                     const std::string& item_name, const std::string& type, const std::string& defaults,
                     Read read) {
  sub->add_option_function<std::string>(
         name,
         [&target, read](const std::string& text) {
           target.clear();
           for (const std::string& s : split_commas(text)) read(s, target.emplace_back());
         },
         help)
      ->check(CLI::Validator(
          [read, item_name](std::string& text) {
            for (const std::string& s : split_commas(text)) {
              T v{};
              if (s.empty()) return "an empty " + item_name + " (two commas, or a comma at an end)";
              if (std::string why = read(s, v); !why.empty()) return why;
            }
            return std::string();
          },
          type))
      ->default_str(defaults);
}

}  // namespace

void add_sweep_command(CLI::App& app, Runner& run) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* sub =
      app.add_subcommand("sweep", "Run the paper's grid of samples x amplitudes and print the rate table");
  sub->add_option("scene", o->scene, "scene with [protocol] stages")->capture_default_str();
  sub->add_option("-o,--out", o->out, "sweep directory (default: out/sweep)")->check(out_directory());
  // The lists are read item by item (add_list_option): CLI11's own splitting drops an empty item
  // ("1,,2" ran two seeds) and clamps a number beyond the range (another sample's seed).
  add_list_option<std::int64_t>(
      sub, "--seeds", o->seeds, "Voronoi seeds, one sample each (comma-separated)", "seed", "SEED,...",
      "1,2,3,4,5,6", [](const std::string& s, std::int64_t& v) -> std::string {
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec != std::errc() || end != s.data() + s.size() || v < 0)
          return "a seed is a whole number from 0 to " + std::to_string(INT64_MAX) + ", got " + s;
        return "";
      });
  add_list_option<double>(sub, "--amplitudes", o->amplitudes,
                          "load amplitudes dsigma/p0 (comma-separated; 0: an unloaded control)", "amplitude",
                          "A,...", "0.001,0.01,0.1,0.6", [](const std::string& s, double& v) -> std::string {
                            char* end = nullptr;
                            v = std::strtod(s.c_str(), &end);
                            if (end != s.c_str() + s.size() || !std::isfinite(v))
                              return "\"" + s + "\" is not a finite number";
                            return v < 0.0 ? "must be >= 0, got " + s : "";
                          });
  sub->add_option("--cycles", o->cycles, "cycles per run (default: the scene's)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--t0", o->t0, "loading half-period t0 in t_s (default: the scene's)")
      ->check(positive_number());
  sub->add_option("--jobs", o->jobs, "runs at a time (each on one thread)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  sub->footer(
      "Example: ratchet sweep assets/scenes/paper.toml --seeds 1,2 --amplitudes 0.01,0.6 --cycles 4 -o "
      "out/sweep\n"
      "Prepares each seed's sample once, cycles it at every amplitude; started again, it skips completed "
      "runs\n"
      "and resumes interrupted ones. Writes rates.csv and rates.md in the sweep directory.");
  sub->callback([o, &run] { run = [o] { return run_sweep(*o); }; });
}

}  // namespace ratchet::app
