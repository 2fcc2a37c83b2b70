// `ratchet bench contacts`: ns per realistic pair for the project's clipper (two pairs a call, as
// the engine's contact loop calls it; one pair a call, overlap(); and its scalar path alone when a
// vector path (AVX-512 or AVX2) is active), a plain world-frame
// Sutherland–Hodgman, and Box2D 2.4.1's b2CollidePolygons (a float manifold for ≤ 8 vertices: a
// speed reference, not a correctness one), all on the same pairs, interleaved in one run.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "ratchet/sim/geometry/overlap.h"
#include "ratchet/sim/geometry/pair_set.h"

#ifdef RATCHET_HAVE_BOX2D
#include <box2d/b2_collision.h>
#include <box2d/b2_polygon_shape.h>
#endif

namespace ratchet::app {

namespace {

struct BenchOptions {
  int pairs = 2000;
  int reps = 15;
  std::uint64_t seed = 1;
};

// The plain method: both polygons to world coordinates, b clipped by every edge line of a with the
// normal computed on the fly, shoelace area. What a first implementation would write.
double world_frame_sh(const ConvexPolygon& a, const Pose& pa, const ConvexPolygon& b, const Pose& pb) {
  constexpr int kCap = 2 * ConvexPolygon::kMaxVertices + 2;
  Vec2 wa[ConvexPolygon::kMaxVertices];
  Vec2 buf0[kCap], buf1[kCap];
  Vec2* cur = buf0;
  Vec2* nxt = buf1;
  const int na = a.size();
  for (int k = 0; k < na; ++k) wa[k] = pa.to_world(a.vertex(k));
  int n = b.size();
  for (int k = 0; k < n; ++k) cur[k] = pb.to_world(b.vertex(k));
  for (int k = 0; k < na && n > 0; ++k) {
    const Vec2 p0 = wa[k], p1 = wa[(k + 1) % na];
    const Vec2 nrm = perp_cw(p1 - p0);
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Vec2& s = cur[i];
      const Vec2& e = cur[(i + 1) % n];
      const double ds = nrm.dot(s - p0), de = nrm.dot(e - p0);
      if (ds <= 0.0) nxt[m++] = s;
      if ((ds < 0.0 && de > 0.0) || (ds > 0.0 && de < 0.0)) nxt[m++] = s + (ds / (ds - de)) * (e - s);
    }
    std::swap(cur, nxt);
    n = m;
  }
  double a2 = 0.0;
  for (int i = 0; i < n; ++i) a2 += cross(cur[i], cur[(i + 1) % n]);
  return 0.5 * a2;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

template <class F>
double time_ns_per_pair(std::size_t count, F&& body) {
  const auto t0 = std::chrono::steady_clock::now();
  body();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(count);
}

int run_bench(const BenchOptions& o) {
  auto made = make_voronoi_sample({20, 20, 1.0, o.seed});
  if (!made) throw std::runtime_error(made.error());
  const VoronoiSample& sample = made.value();
  PairSetDef pdef;
  pdef.count = o.pairs;
  std::vector<GrainPair> all = make_pair_set(sample, pdef), pairs;
  // Box2D holds at most 8 vertices per polygon: all three methods run on the pairs it can take.
  for (const auto& p : all)
    if (sample.grains[p.a].size() <= 8 && sample.grains[p.b].size() <= 8) pairs.push_back(p);

#ifdef RATCHET_HAVE_BOX2D
  std::vector<b2PolygonShape> shapes(sample.grains.size());
  for (std::size_t g = 0; g < sample.grains.size(); ++g) {
    b2Vec2 v[b2_maxPolygonVertices];
    const int n = std::min(sample.grains[g].size(), b2_maxPolygonVertices);
    for (int k = 0; k < n; ++k)
      v[k].Set(static_cast<float>(sample.grains[g].vertex(k).x()),
               static_cast<float>(sample.grains[g].vertex(k).y()));
    if (sample.grains[g].size() <= 8) shapes[g].Set(v, n);
  }
  auto xf = [](const Pose& p) {
    b2Transform t;
    t.p.Set(static_cast<float>(p.r.x()), static_cast<float>(p.r.y()));
    t.q.c = static_cast<float>(p.q.c);
    t.q.s = static_cast<float>(p.q.s);
    return t;
  };
  std::vector<std::pair<b2Transform, b2Transform>> xfs;
  for (const auto& p : pairs) xfs.emplace_back(xf(p.pa), xf(p.pb));
#endif

  volatile double sink = 0.0;
  double acc = 0.0;
  // The methods, each one pass over the pairs.
  auto ours = [&] {
    std::size_t k = 0;
    for (; k + 1 < pairs.size(); k += 2) {
      const GrainPair &p = pairs[k], &q = pairs[k + 1];
      const std::array<Overlap, 2> two = overlap_two(sample.grains[p.a], p.pa, sample.grains[p.b], p.pb,
                                                     sample.grains[q.a], q.pa, sample.grains[q.b], q.pb);
      acc += two[0].area + two[1].area;
    }
    if (k < pairs.size())
      acc += overlap(sample.grains[pairs[k].a], pairs[k].pa, sample.grains[pairs[k].b], pairs[k].pb).area;
  };
  auto one = [&] {
    for (const auto& p : pairs) acc += overlap(sample.grains[p.a], p.pa, sample.grains[p.b], p.pb).area;
  };
  auto scalar = [&] {
    for (const auto& p : pairs)
      acc += overlap_scalar(sample.grains[p.a], p.pa, sample.grains[p.b], p.pb).area;
  };
  auto world = [&] {
    for (const auto& p : pairs) acc += world_frame_sh(sample.grains[p.a], p.pa, sample.grains[p.b], p.pb);
  };
  auto box2d = [&] {
#ifdef RATCHET_HAVE_BOX2D
    int points = 0;
    b2Manifold m;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      b2CollidePolygons(&m, &shapes[pairs[i].a], xfs[i].first, &shapes[pairs[i].b], xfs[i].second);
      points += m.pointCount;
    }
    acc += points;
#endif
  };
  constexpr int kMethods = 5;
  const std::function<void()> method[kMethods] = {ours, one, scalar, world, box2d};
  std::vector<double> t[kMethods];
  std::vector<double>&t_ours = t[0], &t_one = t[1], &t_scalar = t[2], &t_world = t[3], &t_box2d = t[4];
  for (int r = 0; r <= o.reps; ++r) {  // repetition 0 warms up and is not counted
    // The methods run back to back, the first one turning with the repetition: whichever runs
    // first after another method's pass meets cooler caches and branch history (measured, 5-10 %),
    // and the turn gives every method each place alike.
    double ns[kMethods] = {};
    for (int k = 0; k < kMethods; ++k) {
      const int m = (r + k) % kMethods;
      ns[m] = time_ns_per_pair(pairs.size(), method[m]);
    }
#ifndef RATCHET_HAVE_BOX2D
    ns[4] = 0.0;
#endif
    sink = sink + acc;
    if (r == 0) continue;
    for (int m = 0; m < kMethods; ++m) t[m].push_back(ns[m]);
  }
  (void)sink;

  const double mo = median(t_ours), m1 = median(t_one), ms = median(t_scalar), mw = median(t_world),
               mb = median(t_box2d);
  // The ratios are taken within each repetition (the methods run back to back in it) and
  // their median reported: a slow stretch of a shared machine then moves both sides of a ratio.
  auto ratio = [&](const std::vector<double>& t) {
    std::vector<double> r;
    for (std::size_t k = 0; k < t.size() && k < t_box2d.size(); ++k)
      if (t_box2d[k] > 0.0) r.push_back(t[k] / t_box2d[k]);
    return median(r);
  };
  std::printf(
      "ratchet bench contacts: %zu realistic pairs (neighbouring cells of a 20x20 sample, seed %llu,\n"
      "  each turned by up to ±3°, overlap depth 0.1-1 %% of the size), median of %d repetitions\n\n",
      pairs.size(), static_cast<unsigned long long>(o.seed), o.reps);
  std::printf("  %-46s %8s %14s\n", "method", "ns/pair", "ratio to Box2D");
  auto row = [&](const char* name, double ns, const std::vector<double>& t) {
    if (mb > 0.0)
      std::printf("  %-46s %8.1f %14.2f\n", name, ns, ratio(t));
    else
      std::printf("  %-46s %8.1f %14s\n", name, ns, "n/a");
  };
  const std::string path = overlap_path();
  row(path == "avx512" ? "(a) ratchet clipper (body frame, AVX-512)"
      : path == "avx2" ? "(a) ratchet clipper (body frame, AVX2)"
                       : "(a) ratchet clipper (body frame)",
      mo, t_ours);
  row("(a1) the same, one pair a call (overlap())", m1, t_one);
  if (path != "scalar") row("(a') the same, scalar path (RATCHET_SIMD=off)", ms, t_scalar);
  row("(b) world-frame Sutherland-Hodgman", mw, t_world);
#ifdef RATCHET_HAVE_BOX2D
  row("(c) Box2D 2.4.1 b2CollidePolygons", mb, t_box2d);
  const double target = ratio(t_ours);
  std::printf("\n  (a): two pairs a call (overlap_two()), as the engine's contact loop calls the clipper\n");
  std::printf("  ns/pair: medians over the repetitions; ratios: the median of each repetition's ratio\n");
  std::printf("  target (a)/(c) <= 0.50: %s (%.2f)\n", target <= 0.5 ? "met" : "NOT met", target);
#else
  std::printf("  (c) Box2D: not built (install libbox2d-dev and reconfigure)\n");
#endif
  return 0;
}

}  // namespace

void add_bench_contacts_command(CLI::App& bench, Runner& run) {
  auto opts = std::make_shared<BenchOptions>();
  CLI::App* sub =
      bench.add_subcommand("contacts", "ns per realistic grain pair: Ratchet vs world-frame SH vs Box2D");
  sub->add_option("--pairs", opts->pairs, "pairs in the set")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  sub->add_option("--reps", opts->reps, "timed repetitions (median reported)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  sub->add_option("--seed", opts->seed, "seed of the Voronoi sample")
      ->check(non_negative_number())  // CLI11 would read -1 as 2^64 - 1
      ->capture_default_str();
  sub->footer("Example: ratchet bench contacts --pairs 4000 --reps 25");
  sub->callback([opts, &run] { run = [opts] { return run_bench(*opts); }; });
}

}  // namespace ratchet::app
