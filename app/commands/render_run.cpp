// `ratchet render RUN_DIR`: a PNG sequence of a recorded run with the layers chosen (issue 5).
// Frames come from the run's tables: one per cycle end (cycle_grains.csv + cycle_contacts.csv,
// which carry each contact's plastic-slip change over the cycle for the ratchet arrows), or one per
// recorded step of states.csv + contacts.csv (the scene's [output] states_every / contacts_every).
// Drawing and PNG encoding run on render::Sequence's threads; --mp4 assembles a video with ffmpeg.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/frame_layers.h"
#include "io/atomic_file.h"
#include "ratchet/render/sequence.h"
#include "rundir/run_dir.h"
#include "scene/frame_names.h"

namespace ratchet::app {

namespace {

namespace fs = std::filesystem;

struct RenderOptions {
  std::string dir;
  std::string out;  ///< default RUN_DIR/frames
  std::string source = "auto";
  std::vector<std::string> layers = default_frame_layers();
  std::string fill = "none";
  int width = 1280, height = 960;
  int every = 1;  ///< every k-th frame of the source
  bool dark = false, mp4 = false;
  double fps = 10.0;
  double gain = 500.0;
};

/// Frames of states.csv + contacts.csv: every step that has grain rows; displacement and rotation
/// since the first of them, the strain set from run.json, and the HUD's stage, cycle, σ1/p0, γ and
/// Φ from series.csv where it has a row at the same step.
std::vector<Frame> state_frames(const RunDir& run, int every) {
  const CsvTable& s = run.table("states.csv");
  const bool with_contacts = run.has("contacts.csv");
  const std::size_t cs = s.col("step"), ck = s.col("kind"), ci = s.col("id"), cx = s.col("x"),
                    cy = s.col("y"), ca = s.col("angle");
  auto shapes = std::make_shared<std::vector<ConvexPolygon>>();
  for (const GrainDef& g : run.scene().scene.grains) shapes->push_back(g.shape);
  const std::size_t n = shapes->size();
  std::map<std::int64_t, Frame> frames;
  std::vector<Vec2> first_pos(n);
  std::vector<double> first_angle(n);
  std::int64_t first_step = -1;
  static const char* kSides[] = {"bottom", "top", "left", "right"};
  for (std::size_t r = 0; r < s.size(); ++r) {
    const auto step = static_cast<std::int64_t>(s.num(r, cs));
    Frame& f = frames[step];
    if (f.grains.empty())
      f.grains.resize(n), f.shapes = shapes, f.step = step, f.time = step * run.scene().scene.dt,
                          f.friction = run.friction();
    if (first_step < 0) first_step = step;
    if (s.text(r, ck) == "grain") {
      const auto i = static_cast<std::size_t>(std::atoi(s.text(r, ci).c_str()));
      if (i >= n) throw UsageError(s.path().string() + ": grain id out of range for the run's scene");
      f.grains[i].position = Vec2(s.num(r, cx), s.num(r, cy));
      f.grains[i].angle = s.num(r, ca);
      if (step == first_step) first_pos[i] = f.grains[i].position, first_angle[i] = f.grains[i].angle;
      f.grains[i].displacement = f.grains[i].position - first_pos[i];
      f.grains[i].rotation = f.grains[i].angle - first_angle[i];
    } else {
      for (int k = 0; k < 4; ++k)
        if (s.text(r, ci) == kSides[k])
          f.walls[static_cast<std::size_t>(k)] = k <= 1 ? s.num(r, cy) : s.num(r, cx);
    }
  }
  // The steps contacts.csv was written at: a frame at another step shows no contacts though the
  // grains had some (a step of the cadence without rows is one without contacts).
  const std::int64_t every_contacts = run.scene().output.contacts_every;
  if (with_contacts) {
    const CsvTable& c = run.table("contacts.csv");
    const std::size_t ks = c.col("step"), ki = c.col("i"), kj = c.col("j"), kx = c.col("x"), ky = c.col("y"),
                      knx = c.col("nx"), kny = c.col("ny"), kfn = c.col("fn"), kft = c.col("ft"),
                      kxe = c.col("xi_elastic"), kxt = c.col("xi_total"), ksl = c.col("sliding");
    for (std::size_t r = 0; r < c.size(); ++r) {
      const auto it = frames.find(static_cast<std::int64_t>(c.num(r, ks)));
      if (it == frames.end()) continue;
      FrameContact fc;
      fc.i = std::atoi(c.text(r, ki).c_str());
      fc.wall = -1;
      for (int k = 0; k < 4; ++k)
        if (c.text(r, kj) == kSides[k]) fc.wall = k;
      fc.j = fc.wall >= 0 ? -1 - fc.wall : std::atoi(c.text(r, kj).c_str());
      fc.point = Vec2(c.num(r, kx), c.num(r, ky));
      fc.normal = Vec2(c.num(r, knx), c.num(r, kny));
      fc.fn = c.num(r, kfn), fc.ft = c.num(r, kft), fc.xi = c.num(r, kxt) - c.num(r, kxe);
      fc.sliding = c.text(r, ksl) == "1";
      it->second.contacts.push_back(fc);
    }
  }
  std::map<std::int64_t, std::size_t> series_rows;  // step → row of series.csv
  const CsvTable* series = run.has("series.csv") ? &run.table("series.csv") : nullptr;
  if (series)
    for (std::size_t r = 0; r < series->size(); ++r)
      series_rows.emplace(static_cast<std::int64_t>(series->num(r, series->col("step"))), r);
  for (auto& [step, f] : frames) {
    derive_grain_fields(f);
    f.strain_set = run.strain_set();
    f.hud.reference = "step " + std::to_string(first_step);
    const auto at = series_rows.find(step);
    if (at == series_rows.end()) continue;
    const std::size_t r = at->second;
    f.hud.stage = series->text(r, series->col("stage"));
    if (f.hud.stage == "cycle") f.hud.cycle = static_cast<int>(series->num(r, series->col("cycle")));
    if (std::isfinite(run.p0())) f.hud.sigma1_over_p0 = series->num(r, series->col("sigma1")) / run.p0();
    f.hud.gamma = series->num(r, series->col("gamma"));
    f.hud.phi = series->num(r, series->col("phi"));
  }
  std::vector<Frame> out;
  int k = 0, unrecorded = 0;
  for (auto& [step, f] : frames)
    if (k++ % every == 0) {
      unrecorded += with_contacts && (every_contacts <= 0 || step % every_contacts != 0);
      out.push_back(std::move(f));
    }
  // A frame without contact rows shows none: no chains, 0 contacts, a stress or coordination fill
  // of 0. Said, so that it is not read as a packing without contacts.
  if (!with_contacts)
    std::fprintf(stderr,
                 "ratchet render: warning: %s has no contacts.csv (the scene's [output] contacts_every): the "
                 "frames show no contacts, force chains or sliding, and a stress or coordination fill is 0\n",
                 run.dir().c_str());
  else if (unrecorded > 0)
    std::fprintf(stderr,
                 "ratchet render: warning: %d of %zu frames are at steps contacts.csv was not written at "
                 "(states_every and contacts_every differ): those show no contacts\n",
                 unrecorded, out.size());
  return out;
}

int run_render(const RenderOptions& o) {
  const RunDir run(o.dir);
  run.warn_if_unfinished("render");
  const render::Layers layers = frame_layers(o.layers, o.fill, o.gain);
  std::string source = o.source;
  if (source == "auto") source = run.has("cycle_grains.csv") ? "cycles" : "states";
  if (source != "cycles" && source != "states")
    throw UsageError("--source: \"" + o.source + "\" is not auto, cycles or states");
  fs::path out = o.out.empty() ? run.dir() / "frames" : fs::path(o.out);
  if (out.filename().empty()) out = out.parent_path();  // "-o X/"
  // The frames `ratchet run` wrote (its frames.csv lists them) are the run's record: never
  // replaced by a render's.
  std::error_code ec;
  if (out.filename() == "frames" && fs::exists(out.parent_path() / "frames.csv", ec))
    throw UsageError(out.string() + " holds the frames `ratchet run` wrote (" +
                     (out.parent_path() / "frames.csv").string() +
                     " lists them); give -o for this render's frames");

  // Frames from the tables (file order); the colour scale of a fill is fixed over the sequence.
  std::vector<Frame> frames;
  if (source == "cycles") {
    const std::vector<int> cycles = run.frame_cycles();
    for (std::size_t k = 0; k < cycles.size(); k += static_cast<std::size_t>(o.every))
      frames.push_back(run.cycle_frame(cycles[k]));
  } else {
    if (!run.has("states.csv"))
      throw UsageError(run.dir().string() + ": no states.csv to render (the scene's [output] states_every)" +
                       (run.has("cycle_grains.csv") ? "; --source cycles draws its cycle ends" : ""));
    frames = state_frames(run, o.every);
  }
  if (frames.empty()) throw UsageError(run.dir().string() + ": no frames to render");
  render::SequenceOptions so;
  so.directory = out;
  so.width = o.width, so.height = o.height;
  so.theme = o.dark ? render::Theme::kDark : render::Theme::kLight;
  so.layers = layers;
  if (layers.fill != render::GrainFill::kNone) {
    // The union of the frames' ranges. A frame whose values are all 0 (the reference itself:
    // displacement and rotation at N = 0) has no range of its own, only fill_range()'s fallback
    // [0, 1]: taken in, it would wash out every other frame.
    double lo = 1e300, hi = -1e300;
    for (const Frame& f : frames) {
      const std::vector<double> v = render::grain_values(f, layers.fill);
      if (std::none_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x != 0.0; })) continue;
      const auto [a, b] = render::fill_range(v, layers.fill, layers);
      lo = std::min(lo, a), hi = std::max(hi, b);
    }
    if (lo <= hi) so.layers.fill_range = std::make_pair(lo, hi);
  }
  // One force scale for the sequence, so that a chain as wide in two frames carries the same
  // force: the largest of the frames' mean |f_n| (the most loaded frame looks as a single frame
  // would, the others thinner; a smaller reference would cap the loaded frames' chains).
  double reference = 0.0;
  for (const Frame& f : frames) reference = std::max(reference, render::mean_normal_force(f));
  if (reference > 0.0) so.layers.force_reference = reference;
  // One view for the sequence, the union of the frames' bounds: fitted to each frame, a grain
  // thrown across the box made the view zoom after it (impact.toml: 350 px a side, then 160).
  std::array<double, 4> view{1e300, 1e300, -1e300, -1e300};
  for (const Frame& f : frames) {
    const auto b = f.bounds();
    view = {std::min(view[0], b[0]), std::min(view[1], b[1]), std::max(view[2], b[2]),
            std::max(view[3], b[3])};
  }
  if (!frames.empty()) so.layers.view_bounds = view;
  // The ratchet arrows at this gain: clipped at the box, a long arrow loses its head.
  if (layers.ratchet) {
    double longest = 0.0, width = 0.0;
    for (const Frame& f : frames) {
      const auto b = f.bounds();
      width = std::max(width, b[2] - b[0]);
      for (const FrameContact& k : f.contacts)
        if (std::isfinite(k.dxi_cycle)) longest = std::max(longest, std::abs(o.gain * k.dxi_cycle));
    }
    if (const std::string note = long_arrows(longest, width, o.gain, " (cut at its edge)"); !note.empty())
      std::printf("ratchet %s\n", note.c_str());
  }
  // The frames go into a directory beside `out` and replace its frame_*.png only once all are
  // written: an interrupted render leaves the earlier frames as they were (and OUT.partial, which
  // the next render clears).
  const fs::path partial = out.parent_path() / (out.filename().string() + ".partial");
  fs::remove_all(partial, ec);
  if (ec) throw std::runtime_error(partial.string() + ": cannot remove: " + ec.message());
  so.directory = partial;
  render::Sequence seq(so);
  for (Frame& f : frames) seq.push(std::move(f));
  seq.finish();
  io::ensure_directory(out);
  if (fs::is_directory(out, ec))
    for (const fs::directory_entry& e : fs::directory_iterator(out, ec))
      if (e.path().filename().string().starts_with("frame_") && e.path().extension() == ".png")
        fs::remove(e.path(), ec);
  for (const fs::directory_entry& e : fs::directory_iterator(partial)) {
    fs::rename(e.path(), out / e.path().filename(), ec);
    if (ec)
      throw std::runtime_error((out / e.path().filename()).string() +
                               ": cannot move a frame there: " + ec.message());
  }
  fs::remove(partial, ec);
  const render::SequenceStats st = seq.stats();
  std::printf("wrote %d frames (%s, %dx%d) into %s: %.1f ms drawing, %.1f ms encoding per frame\n",
              st.written, source == "cycles" ? "one per cycle end" : "one per recorded step", o.width,
              o.height, out.c_str(), 1e3 * st.render_seconds / st.written,
              1e3 * st.encode_seconds / st.written);
  if (so.layers.fill_range)
    std::printf("  colour scale of the %s fill: %.3g to %.3g (one for the sequence)\n",
                render::to_string(layers.fill), so.layers.fill_range->first, so.layers.fill_range->second);
  if (layers.forces && so.layers.force_reference)
    std::printf("  force chains %g l wide at |f_n| = %.3g k_n l (the largest of the frames' mean |f_n|)\n",
                layers.force_width, *so.layers.force_reference);
  if (o.mp4) {
    const Result<fs::path> video = render::assemble_mp4(out, o.fps);
    if (!video) {
      std::fprintf(stderr, "ratchet: --mp4: %s\n", video.error().c_str());
      return 1;
    }
    std::printf("wrote %s\n", video.value().c_str());
  }
  return 0;
}

}  // namespace

void add_render_command(CLI::App& app, Runner& run) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* sub =
      app.add_subcommand("render", "Draw a recorded run as a PNG sequence (and an mp4 with ffmpeg)");
  sub->add_option("dir", o->dir, "run directory")->required();
  sub->add_option("-o,--out", o->out, "frame directory (default: RUN_DIR/frames)")->check(out_directory());
  sub->add_option("--source", o->source,
                  "auto, cycles (one frame per cycle end) or states (states.csv steps)")
      ->capture_default_str();
  sub->add_option("--layers", o->layers,
                  "layers to draw: grains, walls, forces, sliding, ratchet, strain, hud, scale")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--fill", o->fill, "grain fill: none, rotation, displacement, coordination, stress")
      ->capture_default_str();
  sub->add_option("--width", o->width, "frame width in px")
      ->check(CLI::Range(320, 8192))
      ->capture_default_str();
  sub->add_option("--height", o->height, "frame height in px")
      ->check(CLI::Range(240, 8192))
      ->capture_default_str();
  sub->add_option("--every", o->every, "every k-th frame of the source")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  sub->add_option("--gain", o->gain, "ratchet arrows: length per unit of plastic slip")
      ->check(positive_number())
      ->capture_default_str();
  sub->add_flag("--dark", o->dark, "dark theme");
  CLI::Option* mp4 = sub->add_flag(
      "--mp4", o->mp4,
      "assemble the frames into a video beside their directory with ffmpeg (RUN_DIR/frames.mp4, or "
      "OUT.mp4 with -o OUT)");
  // (Without a video it would set nothing: refused rather than dropped.)
  sub->add_option("--fps", o->fps, "frames per second of the video (with --mp4)")
      ->check(positive_number())
      ->check(CLI::Range(0.0, 1000.0))
      ->needs(mp4)
      ->capture_default_str();
  sub->footer(
      "Example: ratchet render out/paper --layers grains,walls,forces,sliding --fill stress --mp4\n"
      "Writes frame_000000.png, ... into RUN_DIR/frames (drawing and encoding on their own threads).");
  sub->callback([o, &run] { run = [o] { return run_render(*o); }; });
}

}  // namespace ratchet::app
