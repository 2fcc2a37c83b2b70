// `ratchet bench render`: what drawing costs on the paper's 400-grain sample in its compressed
// state (the state `ratchet bench step` caches in out/bench/prepared-stages.bin, reused here): ms
// per frame at 1280 × 960 and 1920 × 1080 with every layer on, drawing and PNG encoding apart
// (medians), the frames per second of a render::Sequence written while the World steps on, and
// how much a frame every 1/20 of a cycle slows the stepping down (measured in the same run).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/prepared_state.h"
#include "io/atomic_file.h"
#include "ratchet/render/layers.h"
#include "ratchet/render/png.h"
#include "ratchet/render/sequence.h"
#include "ratchet/sim/frame.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

namespace {

struct RenderBenchOptions {
  std::string scene = "assets/scenes/paper.toml";
  std::int64_t prepare_steps = 30000;  // as `bench step`, so that both share the cached state
  std::string cache = "out/bench";
  int frames = 15;                    // frames per size for the medians
  int sequence_frames = 4;            // frames of the stepping-overhead runs
  std::int64_t every = 8000;          // steps between frames: 1/20 of a cycle (2 t0/dt = 160000 steps)
  std::int64_t ratchet_steps = 2000;  // steps over which the arrows' Δξ is measured
  int threads = 1;
};

using Clock = std::chrono::steady_clock;
constexpr std::int64_t kCycleSteps = 160000;  // the paper's cycle, 2 t0/dt with t0 = 4000, dt = 0.05
constexpr double kLoad = 1.1;                 // σ1/p0 while the ratchet arrows' slip is measured
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void advance_or_throw(World& w, std::int64_t steps) {
  if (!w.advance(steps)) throw std::runtime_error("bench render: " + w.failure()->message);
}

/// What a Frame is measured against: the state at construction (displacement, rotation, ξ), the
/// central strain set, and HUD readings.
struct Reference {
  std::vector<Vec2> positions;
  std::vector<double> angles;
  std::vector<std::pair<std::uint64_t, double>> xi;
  std::vector<int> strain_set;
  FrameHud hud;

  explicit Reference(const World& w) {
    for (int i = 0; i < w.grain_count(); ++i)
      positions.push_back(w.position(i)), angles.push_back(w.angle(i));
    snapshot_xi(w);
    // The central strain set: grains whose centroid is in the middle half of the box.
    const double x0 = w.wall(WallSide::kLeft).position, x1 = w.wall(WallSide::kRight).position;
    const double y0 = w.wall(WallSide::kBottom).position, y1 = w.wall(WallSide::kTop).position;
    for (int i = 0; i < w.grain_count(); ++i) {
      const Vec2 p = w.position(i);
      if (std::abs(p.x() - 0.5 * (x0 + x1)) < 0.25 * (x1 - x0) &&
          std::abs(p.y() - 0.5 * (y0 + y1)) < 0.25 * (y1 - y0))
        strain_set.push_back(i);
    }
  }
  /// ξ of every grain–grain contact now: the frames' Δξ is measured from here.
  void snapshot_xi(const World& w) {
    xi.clear();
    w.for_each_contact([&](const ContactView& c) {
      if (c.wall < 0) xi.emplace_back(pair_key(c.i, c.j), c.plastic_slip());
    });
    std::sort(xi.begin(), xi.end());
  }
  FrameReference view(const World& w, double p0) {
    hud.stage = "bench";
    hud.sigma1_over_p0 = w.wall(WallSide::kTop).stress / p0;
    const double area = (w.wall(WallSide::kRight).position - w.wall(WallSide::kLeft).position) *
                        (w.wall(WallSide::kTop).position - w.wall(WallSide::kBottom).position);
    double grains = 0.0;
    for (int i = 0; i < w.grain_count(); ++i) grains += w.shape(i).area();
    hud.phi = grains / area;
    return {positions, angles, xi, strain_set, hud};
  }
};

struct SizeResult {
  double render_ms, encode3_ms, encode6_ms, kbytes;
  render::Canvas::FrameStats stats;
};

SizeResult measure_size(const Frame& frame, int width, int height, int n,
                        const std::filesystem::path& sample) {
  render::Canvas canvas(width, height);
  const render::Layers layers = render::Layers::all();
  render::Image img;
  for (int k = 0; k < 2; ++k) {  // warm-up: shader compilation, first-touch of the buffers
    canvas.begin();
    render::draw_frame(canvas, frame, layers);
    canvas.end(img);
  }
  std::vector<double> draw, enc3, enc6;
  std::size_t bytes = 0;
  for (int k = 0; k < n; ++k) {
    auto t0 = Clock::now();
    canvas.begin();
    render::draw_frame(canvas, frame, layers);
    canvas.end(img);
    draw.push_back(since(t0) * 1e3);
    t0 = Clock::now();
    bytes = render::encode_png(img, {.level = 3}).size();
    enc3.push_back(since(t0) * 1e3);
    t0 = Clock::now();
    render::encode_png(img, {.level = 6});
    enc6.push_back(since(t0) * 1e3);
  }
  render::write_png(sample, img, {.level = 6});
  return {median(draw), median(enc3), median(enc6), static_cast<double>(bytes) / 1024.0,
          canvas.last_frame_stats()};
}

int run_render_bench(const RenderBenchOptions& o) {
  const SceneFile file = load_scene_file(o.scene);
  World world = prepared_state(file, o.prepare_steps, o.cache);
  world.set_threads(o.threads);
  const double p0 = world.wall(WallSide::kTop).stress > 0.0 ? world.wall(WallSide::kTop).stress : 1.0;
  const auto shapes = share_shapes(world);

  // A frame with everything on: load the top wall to kLoad p0, so that contacts slide, and let the
  // ratchet arrows show the plastic slip of a stretch after the first response (a stand-in for
  // one cycle's Δξ).
  Reference ref(world);
  world.set_wall_stress(WallSide::kTop, kLoad * p0);
  advance_or_throw(world, o.ratchet_steps);
  ref.snapshot_xi(world);
  advance_or_throw(world, o.ratchet_steps);
  const Frame frame = make_frame(world, ref.view(world, p0), shapes);
  int sliding = 0, arrows = 0, gg = 0;
  for (const FrameContact& c : frame.contacts)
    sliding += c.sliding, arrows += std::isfinite(c.dxi_cycle), gg += c.wall < 0;
  std::printf(
      "frame: %zu grains, %d grain-grain contacts (%d sliding), %d ratchet arrows, all layers on (fill: mean "
      "stress)\n",
      frame.grains.size(), gg, sliding, arrows);
  std::printf(
      "  (arrows: the plastic slip of the second %lld steps at sigma1 = %.2g p0, a stand-in for one "
      "cycle's)\n\n",
      static_cast<long long>(o.ratchet_steps), kLoad);

  io::ensure_directory(o.cache);
  std::printf("%-11s %10s %19s %19s %8s %10s   (medians of %d frames)\n", "size", "render ms",
              "encode ms (zlib 3)", "encode ms (zlib 6)", "PNG kB", "triangles", o.frames);
  for (auto [w, h] : {std::pair{1280, 960}, std::pair{1920, 1080}}) {
    const std::string name = std::to_string(w) + "x" + std::to_string(h);
    const SizeResult r =
        measure_size(frame, w, h, o.frames, std::filesystem::path(o.cache) / ("render-" + name + ".png"));
    std::printf("%-11s %10.1f %19.1f %19.1f %8.0f %10d\n", name.c_str(), r.render_ms, r.encode3_ms,
                r.encode6_ms, r.kbytes, r.stats.triangles);
  }
  std::printf("sample images: %s/render-1280x960.png, render-1920x1080.png\n\n", o.cache.c_str());

  // A sequence written while the World steps on; the engine thread only makes and pushes Frames.
  const std::filesystem::path dir = std::filesystem::path(o.cache) / "render-sequence";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  const auto options = [&] {
    render::SequenceOptions s;
    s.directory = dir;
    s.layers = render::Layers::all();
    return s;
  };
  {
    render::Sequence seq(options());
    const int n = 3 * o.frames;
    const auto t0 = Clock::now();
    for (int k = 0; k < n; ++k) {
      advance_or_throw(world, 100);
      seq.push(make_frame(world, ref.view(world, p0), shapes));
    }
    seq.finish();
    const double s = since(t0);
    const render::SequenceStats st = seq.stats();
    std::printf(
        "sequence 1280x960, a frame every 100 steps: %d frames in %.2f s = %.1f frames/s "
        "(render %.1f ms + encode %.1f ms per frame, on their own threads)\n",
        st.written, s, st.written / s, 1e3 * st.render_seconds / st.written,
        1e3 * st.encode_seconds / st.written);
  }

  // The slow-down of stepping with a frame every `every` steps: plain, with the writer, plain
  // again (the mean of the plain runs is the reference, so drift of the machine cancels).
  const std::int64_t steps = o.every * o.sequence_frames;
  const auto plain = [&] {
    const auto t0 = Clock::now();
    advance_or_throw(world, steps);
    return since(t0);
  };
  const double plain1 = plain();
  double with = 0.0, drain = 0.0;
  {
    render::Sequence seq(options());
    const auto t0 = Clock::now();
    for (int k = 0; k < o.sequence_frames; ++k) {
      advance_or_throw(world, o.every);
      seq.push(make_frame(world, ref.view(world, p0), shapes));
    }
    with = since(t0);
    const auto t1 = Clock::now();
    seq.finish();
    drain = since(t1);
  }
  const double plain2 = plain();
  const double base = 0.5 * (plain1 + plain2);
  const double per = 1e6 / static_cast<double>(steps);
  std::printf(
      "stepping %lld steps (%d thread%s), a 1280x960 frame every %lld steps (1/%.3g of a cycle of %lld "
      "steps: "
      "t0 = 4000, dt = 0.05):\n"
      "  %.1f us/step without the writer (runs before and after: %.1f, %.1f), %.1f with it: slow-down %.3fx "
      "(target <= 1.10 at 1/20 of a cycle); the last frame's drain after the run: %.0f ms\n",
      static_cast<long long>(steps), o.threads, o.threads == 1 ? "" : "s", static_cast<long long>(o.every),
      static_cast<double>(kCycleSteps) / static_cast<double>(o.every), static_cast<long long>(kCycleSteps),
      base * per, plain1 * per, plain2 * per, with * per, with / base, drain * 1e3);
  return 0;
}

}  // namespace

void add_bench_render_command(CLI::App& bench, Runner& run) {
  auto o = std::make_shared<RenderBenchOptions>();
  CLI::App* cmd =
      bench.add_subcommand("render", "Cost of drawing and encoding frames of the compressed paper sample");
  cmd->add_option("--frames", o->frames, "Frames per size for the medians")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--sequence-frames", o->sequence_frames, "Frames of the stepping-overhead run")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--every", o->every, "Steps between frames in the stepping-overhead run")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{100000000}));
  cmd->add_option("--threads", o->threads, "Threads of the stepping World")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--scene", o->scene, "Scene to benchmark")->capture_default_str();
  cmd->add_option("--prepare-steps", o->prepare_steps,
                  "Steps that compress the sample (shared with bench step)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{10000000}));
  cmd->add_option("--cache", o->cache, "Directory of the cached state, the sample images and the sequence")
      ->check(out_directory())
      ->capture_default_str();
  cmd->footer("Example: ratchet bench render --frames 15");
  cmd->callback([o, &run] { run = [o] { return run_render_bench(*o); }; });
}

}  // namespace ratchet::app
