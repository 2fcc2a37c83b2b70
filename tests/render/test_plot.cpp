// The plot module: tick generator and label formatter as functions, axis fitting, layout (data
// inside the axes box), pixels of a rendered plot, and the CSV it was drawn from.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "ratchet/render/plot.h"
#include "render/frames.h"

using namespace ratchet;
using namespace ratchet::render;
using namespace ratchet::testing;

namespace {
// strtod reads the whole label back.
double parse(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  INFO("label '" << s << "'");
  REQUIRE(!s.empty());
  REQUIRE(end == s.c_str() + s.size());
  return v;
}
bool is_125(double step) {
  const double m = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::abs(m - 1) < 1e-9 || std::abs(m - 2) < 1e-9 || std::abs(m - 5) < 1e-9;
}
}  // namespace

TEST_CASE("ticks: nice_step is 1, 2 or 5 times a power of ten, near the target count",
          "[render][plot][ticks]") {
  CHECK(nice_step(10, 5) == Approx(2));
  CHECK(nice_step(1, 5) == Approx(0.2));
  CHECK(nice_step(100, 4) == Approx(20));
  CHECK(nice_step(0.0037, 5) == Approx(0.001));
  CHECK(nice_step(7, 7) == Approx(1));
  for (double span : {1e-7, 3.3e-3, 0.7, 1.0, 2.5, 13.0, 999.0, 4.2e8})
    for (int target : {3, 5, 8}) {
      const double step = nice_step(span, target);
      CHECK(is_125(step));
      const double n = span / step;
      CHECK(n >= 0.4 * target);
      CHECK(n <= 2.5 * target);
    }
}

TEST_CASE("ticks: linear ticks lie in the range, evenly, and their labels read back as their values",
          "[render][plot][ticks]") {
  for (auto [lo, hi] :
       {std::pair{0.0, 1.0}, std::pair{-3.7, 12.2}, std::pair{1e-5, 7e-5}, std::pair{-0.013, 0.0},
        std::pair{2e5, 9.3e5}, std::pair{0.1, 0.30000000000000004}, std::pair{99.5, 100.25}}) {
    const std::vector<Tick> t = linear_ticks(lo, hi, 6);
    INFO("range " << lo << " .. " << hi);
    REQUIRE(t.size() >= 3);
    CHECK(t.size() <= 15);
    const double step = t[1].value - t[0].value;
    CHECK(is_125(step));
    for (std::size_t k = 0; k < t.size(); ++k) {
      CHECK(t[k].value >= lo - 1e-9 * step);
      CHECK(t[k].value <= hi + 1e-9 * step);
      if (k) CHECK(t[k].value - t[k - 1].value == Approx(step).epsilon(1e-9));
      CHECK(parse(t[k].label) == Approx(t[k].value).margin(1e-9 * step));
      CHECK(t[k].label != "-0");
    }
  }
}

TEST_CASE("ticks: an axis of counts (min_step 1) never ticks between whole numbers",
          "[render][plot][ticks]") {
  // Three cycles: without the floor the 1-2-5 step for 8 ticks is 0.5.
  CHECK(linear_ticks(0.0, 3.0, 8)[1].value == Approx(0.5));
  const std::vector<Tick> t = linear_ticks(-0.15, 3.15, 8, 1.0);
  REQUIRE(t.size() == 4);
  for (std::size_t k = 0; k < t.size(); ++k) {
    CHECK(t[k].value == static_cast<double>(k));
    CHECK(t[k].label == std::to_string(k));
  }
  // A wide range keeps its own step: the floor only ever raises it.
  const std::vector<Tick> wide = linear_ticks(0.0, 1000.0, 6, 1.0), free = linear_ticks(0.0, 1000.0, 6);
  REQUIRE(wide.size() == free.size());
  for (std::size_t k = 0; k < wide.size(); ++k) CHECK(wide[k].value == free[k].value);
  // Through the layout: the axis's min_step reaches its ticks.
  Plot p;
  p.x.min_step = 1.0;
  p.line("γ_N", {0, 1, 2, 3}, {0.0, 0.008, 0.010, 0.011});
  Canvas c(1200, 900);
  for (const Tick& k : p.layout(c, c.bounds()).x_ticks) CHECK(k.value == std::round(k.value));
}

TEST_CASE("ticks: labels are short, exact and never -0", "[render][plot][ticks]") {
  CHECK(format_tick(0.30000000000000004, 0.1) == "0.3");
  CHECK(format_tick(-0.0, 1) == "0");
  CHECK(format_tick(1e-17, 0.1) == "0");
  CHECK(format_tick(-1.5, 0.5) == "-1.5");
  CHECK(format_tick(100, 20) == "100");
  CHECK(format_tick(0.25, 0.05) == "0.25");
  CHECK(format_tick(2.5e-5, 5e-6) == "2.5e-5");
  CHECK(format_tick(3e-5, 1e-5) == "3e-5");
  CHECK(format_tick(1e6, 2e5) == "1e6");
  CHECK(format_tick(1.2e5, 2e4) == "1.2e5");
  CHECK(format_tick(0.001, 0.001) == "0.001");
  CHECK(format_tick(5e-5, 5e-5, TickFormat::kFixed) == "0.00005");
  CHECK(format_tick(2e-4, 5e-5, TickFormat::kExponent) == "2e-4");
  CHECK(format_tick(1.5e-4, 5e-5, TickFormat::kExponent) == "1.5e-4");
}

TEST_CASE("ticks: all labels of an axis share one format", "[render][plot][ticks]") {
  const auto same_format = [](const std::vector<Tick>& ticks) {
    int exp = 0, fixed = 0;
    for (const Tick& t : ticks) {
      if (t.label.empty() || t.label == "0") continue;
      (t.label.find('e') != std::string::npos ? exp : fixed)++;
    }
    return exp == 0 || fixed == 0;
  };
  CHECK(same_format(linear_ticks(0.0, 3e-4)));  // not "5e-5" beside "0.00010"
  CHECK(same_format(linear_ticks(-2e5, 9e5)));
  CHECK(same_format(linear_ticks(0.0, 1.0)));
  CHECK(same_format(log_ticks(1e-6, 10)));  // not "1e-5" beside "0.001"
  CHECK(same_format(log_ticks(1e-3, 1e2)));
  for (const Tick& t : log_ticks(1e-3, 1e2))
    if (t.major) CHECK(t.label.find('e') == std::string::npos);
}

TEST_CASE("ticks: log ticks label decades (or 1-2-5 within a few), minor ticks unlabelled",
          "[render][plot][ticks]") {
  const std::vector<Tick> d = log_ticks(1e-3, 1e2);
  std::vector<double> majors;
  for (const Tick& t : d) {
    if (t.major)
      majors.push_back(parse(t.label));
    else
      CHECK(t.label.empty());
  }
  REQUIRE(majors.size() == 6);
  for (std::size_t k = 0; k < majors.size(); ++k) CHECK(majors[k] == Approx(std::pow(10.0, -3.0 + k)));
  CHECK(d.size() > 30);  // 2…9 of each decade as minor ticks

  std::vector<double> few;
  for (const Tick& t : log_ticks(2, 30))
    if (t.major) few.push_back(parse(t.label));
  CHECK(few == std::vector<double>{2, 5, 10, 20});

  int labelled = 0;
  for (const Tick& t : log_ticks(1e-12, 1e12, 6)) labelled += t.major;
  CHECK(labelled >= 3);
  CHECK(labelled <= 9);

  const std::vector<Tick> narrow = log_ticks(3.0, 4.0);  // no 1, 2 or 5 inside: linear ticks
  REQUIRE(narrow.size() >= 3);
  for (const Tick& t : narrow) CHECK(parse(t.label) == Approx(t.value));
  CHECK(log_ticks(-1.0, 10.0).empty());
}

TEST_CASE("axes: the fitted range holds all the data with its margin", "[render][plot]") {
  Axis a;
  const AxisRange r = fit_axis(a, {3.0, -1.0, 7.0, std::nan(""), 2.0});
  CHECK(r.lo == Approx(-1.0 - 0.05 * 8));
  CHECK(r.hi == Approx(7.0 + 0.05 * 8));
  a.scale = Scale::kLog;
  const AxisRange g = fit_axis(a, {1e-3, 0.0, -5.0, 10.0});  // non-positive values cannot be shown
  CHECK(g.lo == Approx(std::pow(10.0, -3.0 - 0.2)));
  CHECK(g.hi == Approx(std::pow(10.0, 1.0 + 0.2)));
  a.min = 1e-5;
  CHECK(fit_axis(a, {1e-3, 10.0}).lo == 1e-5);
  const AxisRange one = fit_axis(Axis{}, {5.0});
  CHECK(one.lo < 5.0);
  CHECK(one.hi > 5.0);
}

TEST_CASE("plot: every data point maps inside the axes box, and the box inside the area", "[render][plot]") {
  Plot p;
  p.title = "q vs γ";
  p.x.label = "γ";
  p.y.label = "q / p₀";
  std::vector<double> x, y;
  for (int k = 0; k <= 100; ++k) x.push_back(0.01 * k), y.push_back(std::sin(0.2 * k) * 3.0 + 1e-3 * k);
  p.line("loading", x, y);
  p.markers("samples", {0.1, 0.5, 0.9}, {-2.5, 0.0, 3.2}, Marker::kSquare);
  p.hline(0.0, "q = 0");
  Canvas c(800, 600);
  const PlotLayout l = p.layout(c, c.bounds());
  CHECK(l.box.x0 > l.area.x0);
  CHECK(l.box.y0 > l.area.y0);
  CHECK(l.box.x1 < l.area.x1);
  CHECK(l.box.y1 < l.area.y1);
  for (const Series& s : p.series)
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      const auto px = l.to_pixel(s.x[k], s.y[k]);
      REQUIRE(px);
      CHECK(l.box.contains(*px));
    }
  // Ticks inside the range, labels readable numbers.
  for (const Tick& t : l.x_ticks) CHECK((t.value >= l.x.lo && t.value <= l.x.hi));
  for (const Tick& t : l.y_ticks) CHECK(parse(t.label) == Approx(t.value).margin(1e-9));
  CHECK(l.x_ticks.size() >= 3);
  CHECK(l.y_ticks.size() >= 3);
  // Higher values are higher on screen.
  CHECK(l.to_pixel(0.5, 2.0)->y < l.to_pixel(0.5, 1.0)->y);
}

TEST_CASE("plot: the rendered axes, series, labels and legend are where the layout says", "[render][plot]") {
  Plot p;
  p.x.label = "Δσ/p₀";
  p.y.label = "Δγ/ΔN";
  p.x.scale = p.y.scale = Scale::kLog;
  p.markers("samples", {0.1, 0.3, 1.0}, {1e-6, 1e-5, 3e-4}, Marker::kCircle).labels = {"", "", "A"};
  p.through(0.1, 1e-6, 1.0, 1e-4, "slope 2");
  Canvas c(900, 700);
  const PlotLayout l = p.layout(c, c.bounds());
  const Image img = p.render(c);
  const Palette& pal = palette(Theme::kLight);
  // The axes frame: the box's left edge is foreground ink over its height.
  int frame_ink = 0;
  for (int y = static_cast<int>(l.box.y0) + 2; y < static_cast<int>(l.box.y1) - 2; ++y)
    frame_ink += count(
                     img, [](Color q) { return q.r < 160; }, static_cast<int>(l.box.x0) - 1, y,
                     static_cast<int>(l.box.x0) + 2, y + 1) > 0;  // the 1 px line may straddle two pixels
  CHECK(frame_ink > 0.9 * (l.box.height() - 4));
  // Each marker's centre has the series colour.
  for (std::size_t k = 0; k < 3; ++k) {
    const PixelPos q = *l.to_pixel(p.series[0].x[k], p.series[0].y[k]);
    CHECK(near(img.at(static_cast<int>(q.x), static_cast<int>(q.y)), pal.series[0], 10));
  }
  // The point label "A" is ink up and right of its point: there is more ink there than without it.
  const PixelPos a = *l.to_pixel(1.0, 3e-4);
  const auto dark_near_a = [&](const Image& im) {
    return count(
        im, [](Color q) { return q.r < 100 && q.g < 100 && q.b < 100; }, static_cast<int>(a.x) + 4,
        static_cast<int>(a.y) - 40, static_cast<int>(a.x) + 40, static_cast<int>(a.y) - 4);
  };
  Plot unlabelled = p;
  unlabelled.series[0].labels.clear();
  CHECK(dark_near_a(img) > dark_near_a(unlabelled.render(c)) + 10);
  // Tick labels are drawn: ink below the box, left of the box.
  CHECK(count(
            img, [](Color q) { return q.r < 100; }, static_cast<int>(l.box.x0),
            static_cast<int>(l.box.y1) + 4, static_cast<int>(l.box.x1),
            static_cast<int>(l.box.y1) + 40) > 100);
  CHECK(count(
            img, [](Color q) { return q.r < 100; }, 0, static_cast<int>(l.box.y0),
            static_cast<int>(l.box.x0) - 8, static_cast<int>(l.box.y1)) > 100);
  // The reference line crosses the box in the muted colour (a power law is straight on log–log).
  const PixelPos m = *l.to_pixel(std::sqrt(0.1 * 1.0), 1e-5);
  CHECK(count(
            img, [&](Color q) { return near(q, pal.muted, 60); }, static_cast<int>(m.x) - 4,
            static_cast<int>(m.y) - 4, static_cast<int>(m.x) + 5, static_cast<int>(m.y) + 5) > 0);
}

TEST_CASE("plot: point labels that would collide are set on other sides of their points", "[render][plot]") {
  // Five labelled points a few pixels apart: upper right, the first side, is free for the first
  // only; every label must still lie inside the axes box and cover no other.
  Plot p;
  p.x.min = 0.0, p.x.max = 1.0, p.y.min = 0.0, p.y.max = 1.0;
  p.markers("times", {0.50, 0.502, 0.504, 0.1, 0.98}, {0.50, 0.502, 0.498, 0.1, 0.98}).labels = {
      "0 t0", "0.5 t0", "1 t0", "far", "corner"};
  Canvas c(800, 600);
  const PlotLayout l = p.layout(c, c.bounds());
  REQUIRE(l.labels.size() == 5);
  CHECK(l.labels[0].h == Align::kStart);  // the first label takes the upper right
  CHECK(l.labels[0].v == Align::kEnd);
  for (std::size_t a = 0; a < l.labels.size(); ++a) {
    const PixelRect& r = l.labels[a].box;
    INFO("label " << l.labels[a].text);
    CHECK(r.width() > 5.0);
    CHECK((r.x0 >= l.box.x0 && r.x1 <= l.box.x1 && r.y0 >= l.box.y0 && r.y1 <= l.box.y1));
    for (std::size_t b = a + 1; b < l.labels.size(); ++b) {
      const PixelRect& q = l.labels[b].box;
      const bool overlap = r.x0 < q.x1 && q.x0 < r.x1 && r.y0 < q.y1 && q.y0 < r.y1;
      CHECK_FALSE(overlap);
    }
  }
  // The corner point's label cannot go up or right: it hangs to the lower left.
  CHECK(l.labels[4].h == Align::kEnd);
  CHECK(l.labels[4].v == Align::kStart);
  // Ten labels at one point: four sides, so at most four are drawn, none over another.
  Plot crowd;
  crowd.x.min = 0.0, crowd.x.max = 1.0, crowd.y.min = 0.0, crowd.y.max = 1.0;
  crowd.markers("", std::vector<double>(10, 0.5), std::vector<double>(10, 0.5)).labels =
      std::vector<std::string>(10, "5.5 t0");
  const PlotLayout lc = crowd.layout(c, c.bounds());
  CHECK(lc.labels.size() == 4);
  for (std::size_t a = 0; a < lc.labels.size(); ++a)
    for (std::size_t b = a + 1; b < lc.labels.size(); ++b) {
      const PixelRect &r = lc.labels[a].box, &q = lc.labels[b].box;
      CHECK_FALSE((r.x0 < q.x1 && q.x0 < r.x1 && r.y0 < q.y1 && q.y0 < r.y1));
    }
  CHECK(crowd.csv().find("5.5 t0") != std::string::npos);
  // And the pixels agree: ink in each label's box.
  const Image img = p.render(c);
  for (const PlacedLabel& q : l.labels)
    CHECK(count(
              img, [](Color k) { return k.r < 100 && k.g < 100 && k.b < 100; }, static_cast<int>(q.box.x0),
              static_cast<int>(q.box.y0), static_cast<int>(q.box.x1) + 1,
              static_cast<int>(q.box.y1) + 1) > 5);
}

TEST_CASE("plot: a ray is drawn from its first point on, a through line across the box", "[render][plot]") {
  Plot p;
  p.x.min = -1.0, p.x.max = 1.0, p.y.min = -1.0, p.y.max = 1.0;
  p.scatter("", {0.0}, {0.0});
  RefLine& ray = p.through(0.0, 0.0, 1.0, 0.5, "|f_t| = μ f_n");
  ray.ray = true, ray.dashed = false, ray.width = 4.0;
  Canvas c(800, 600);
  const Palette& pal = palette(Theme::kLight);
  const auto ink_at = [&](const Plot& q, double x) {
    const PlotLayout l = q.layout(c, c.bounds());
    const Image img = q.render(c);
    const PixelPos m = *l.to_pixel(x, 0.5 * x);
    return count(
        img, [&](Color k) { return near(k, pal.muted, 40); }, static_cast<int>(m.x) - 3,
        static_cast<int>(m.y) - 3, static_cast<int>(m.x) + 4, static_cast<int>(m.y) + 4);
  };
  CHECK(ink_at(p, 0.6) > 0);    // ahead of the apex
  CHECK(ink_at(p, -0.6) == 0);  // behind it: nothing
  Plot line = p;
  line.ref_lines[0].ray = false;
  CHECK(ink_at(line, -0.6) > 0);  // the same line without the ray flag goes on through
  CHECK(p.csv().find("ray") != std::string::npos);
}

TEST_CASE("plot: a thick line turning back draws no spike past its turning point", "[render][plot]") {
  // Up to (1, 1) and straight back down beside itself: joined by the mean of the two segments'
  // normals, ImGui's polyline shot a spike out beyond y = 1 (fig1c's loops dipped below q = 0).
  Plot p;
  p.x.min = 0.0, p.x.max = 2.0, p.y.min = 0.0, p.y.max = 2.0;
  p.line("q", {0.5, 1.0, 1.02}, {0.0, 1.0, 0.0}).width = 6.0;
  Canvas c(800, 600);
  const PlotLayout l = p.layout(c, c.bounds());
  const Image img = p.render(c);
  const Palette& pal = palette(Theme::kLight);
  const PixelPos top = *l.to_pixel(1.0, 1.0);
  const double half = 0.5 * 6.0 * l.unit;
  const auto ink = [&](int y0, int y1) {
    return count(
        img, [&](Color k) { return near(k, pal.series[0], 60); }, static_cast<int>(top.x) - 40, y0,
        static_cast<int>(top.x) + 40, y1);
  };
  CHECK(ink(static_cast<int>(top.y - half) - 1, static_cast<int>(top.y) + 1) > 0);  // the joint is drawn
  CHECK(ink(static_cast<int>(top.y - half) - 30, static_cast<int>(top.y - half) - 2) ==
        0);  // nothing above it
}

TEST_CASE("plot: dashed and dotted lines leave gaps along their path, their pattern running through points",
          "[render][plot]") {
  // A horizontal line of many close points (as a series through the cycles is): along its middle
  // row, the solid line is inked everywhere; a dashed one in runs about 6 widths long with gaps of
  // about 3.5; a dotted one with less ink than the dashed. The pattern does not start again at each
  // point (it would then be solid between points closer than a dash).
  std::vector<double> x, y;
  for (int k = 0; k <= 400; ++k) x.push_back(0.1 + 0.002 * k), y.push_back(0.5);
  Canvas c(1000, 600);
  const Palette& pal = palette(Theme::kLight);
  double unit = 0.0;
  const auto row_ink = [&](Dash d, int& runs) {
    Plot p;
    p.x.min = 0.0, p.x.max = 1.0, p.y.min = 0.0, p.y.max = 1.0;
    p.legend = LegendPos::kNone;
    Series& s = p.line("line", x, y);
    s.width = 4.0, s.dash = d;
    const PlotLayout l = p.layout(c, c.bounds());
    unit = l.unit;
    const Image img = p.render(c);
    const PixelPos a = *l.to_pixel(0.12, 0.5), b = *l.to_pixel(0.88, 0.5);
    const int row = static_cast<int>(a.y);
    int inked = 0;
    bool was = false;
    runs = 0;
    for (int px = static_cast<int>(a.x); px <= static_cast<int>(b.x); ++px) {
      const bool on = near(img.at(px, row), pal.series[0], 60);
      inked += on, runs += on && !was, was = on;
    }
    return std::pair{inked, static_cast<int>(b.x) - static_cast<int>(a.x) + 1};
  };
  int solid_runs = 0, dashed_runs = 0, dotted_runs = 0;
  const auto [solid, span] = row_ink(Dash::kSolid, solid_runs);
  const auto [dashed, span2] = row_ink(Dash::kDashed, dashed_runs);
  const auto [dotted, span3] = row_ink(Dash::kDotted, dotted_runs);
  CHECK(solid == span);
  CHECK(solid_runs == 1);
  // Dashes of 6 widths, gaps of 3.5 (the width is 4 × the layout's unit, in px).
  CHECK(dashed == Approx(span * 6.0 / 9.5).epsilon(0.1));
  CHECK(dashed_runs == Approx(span / (9.5 * 4.0 * unit)).margin(2));
  CHECK(dotted < dashed);
  CHECK(dotted_runs > dashed_runs);
}

TEST_CASE("plot: a dashed line to a point far off fixed axes is dashed inside them only", "[render][plot]") {
  // From the middle of fixed axes to a point 1e9 of their spans away (1e11 px): the dashes were made
  // all along the segment, off the canvas too, which did not finish. Inside the box it is still
  // dashed (gaps along it), and a point at infinity is left out like a NaN.
  Canvas c(600, 400);
  const Palette& pal = palette(Theme::kLight);
  for (const double far : {1e9, std::numeric_limits<double>::infinity()}) {
    Plot p;
    p.x.min = 0.0, p.x.max = 1.0, p.y.min = 0.0, p.y.max = 1.0;
    p.legend = LegendPos::kNone;
    Series& s = p.line("line", {0.1, 0.5, far}, {0.5, 0.5, 0.5});
    s.width = 4.0, s.dash = Dash::kDashed;
    const PlotLayout l = p.layout(c, c.bounds());
    const Image img = p.render(c);
    const PixelPos a = *l.to_pixel(0.12, 0.5), b = *l.to_pixel(0.98, 0.5);
    int inked = 0, runs = 0;
    bool was = false;
    for (int px = static_cast<int>(a.x); px <= static_cast<int>(b.x); ++px) {
      const bool on = near(img.at(px, static_cast<int>(a.y)), pal.series[0], 60);
      inked += on, runs += on && !was, was = on;
    }
    INFO("far = " << far);
    CHECK(runs >= (std::isfinite(far) ? 6 : 3));
    CHECK(inked < 0.8 * (b.x - a.x));
  }
}

TEST_CASE("plot: a line with points has a marker at each point and each point once in its CSV",
          "[render][plot]") {
  Plot p;
  p.x.min = 0.0, p.x.max = 4.0, p.y.min = 0.0, p.y.max = 4.0;
  Series& s = p.line("γ_N", {1.0, 2.0, 3.0}, {1.0, 3.0, 2.0});
  s.points = true, s.size = 14.0;
  Canvas c(800, 600);
  const PlotLayout l = p.layout(c, c.bounds());
  const Palette& pal = palette(Theme::kLight);
  const Image with = p.render(c);
  Plot bare = p;
  bare.series[0].points = false;
  const Image without = bare.render(c);
  // The marker's dark outline ring around each point, a few pixels out (the line alone has none).
  const auto dark = [&](const Image& img, PixelPos q) {
    return count(
        img, [](Color k) { return k.r < 90 && k.g < 90 && k.b < 90; }, static_cast<int>(q.x) - 9,
        static_cast<int>(q.y) - 9, static_cast<int>(q.x) + 10, static_cast<int>(q.y) + 10);
  };
  for (std::size_t k = 0; k < 3; ++k) {
    const PixelPos q = *l.to_pixel(s.x[k], s.y[k]);
    CHECK(dark(with, q) > dark(without, q) + 10);
    CHECK(near(with.at(static_cast<int>(q.x), static_cast<int>(q.y)), pal.series[0], 10));
  }
  std::istringstream in(p.csv());
  std::string row;
  int rows = 0;
  while (std::getline(in, row)) rows += row.rfind("γ_N,", 0) == 0;
  CHECK(rows == 3);
}

TEST_CASE("plot: the CSV holds the data drawn, with a header line of column names", "[render][plot]") {
  Plot p;
  p.title = "force loops";
  p.x.label = "f_n";
  p.y.label = "f_t, tangential";
  p.scatter("contacts", {0.1, 0.2}, {0.01, -0.02});
  p.line("", {1.0 / 3.0}, {2.0 / 3.0}).labels = {"p, q"};
  p.through(0, 0, 1, 0.25, "|f_t| = μ f_n");
  p.hline(0.0);
  const std::string csv = p.csv();
  std::istringstream in(csv);
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  REQUIRE(rows.size() == 1 + 2 + 1 + 2 + 1);
  CHECK(rows[0] == "series,f_n,\"f_t, tangential\",label");
  CHECK(rows[1] == "contacts,0.10000000000000001,0.01,");
  CHECK(rows[3] == "series 2,0.33333333333333331,0.66666666666666663,\"p, q\"");
  CHECK(std::strtod("0.33333333333333331", nullptr) == 1.0 / 3.0);  // %.17g reads back exactly
  CHECK(rows[4] == "reference: |f_t| = μ f_n,0,0,through");
  CHECK(rows[6] == "reference: 2,,0,horizontal");
  CHECK(csv.find("# force loops") == 0);

  const ScratchDir dir("plot");
  Canvas c(640, 480);
  write_plot(dir / "fig.png", c, p);
  CHECK(std::filesystem::file_size(dir / "fig.png") > 1000);
  std::ifstream f(dir / "fig.csv");
  CHECK(std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()) == csv);
}
