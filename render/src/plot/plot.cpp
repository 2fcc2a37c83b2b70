// Plot layout and drawing: margins from the measured tick labels, grid, reference lines, series
// (clipped to the axes box), axes, labels, legend.
//
// [SECTION] index
//   builders   Plot::line, scatter, markers, hline, vline, through
//   layout     ranges, ticks, margins → PlotLayout
//   drawing    grid, reference lines, series, markers, axes and labels, legend
#include "ratchet/render/plot.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

namespace ratchet::render {

// [SECTION] builders
namespace {
Series& add(Plot& p, Series::Kind kind, std::string name, std::vector<double> xs, std::vector<double> ys) {
  Series s;
  s.kind = kind, s.name = std::move(name), s.x = std::move(xs), s.y = std::move(ys);
  p.series.push_back(std::move(s));
  return p.series.back();
}
}  // namespace

Series& Plot::line(std::string name, std::vector<double> xs, std::vector<double> ys) {
  return add(*this, Series::Kind::kLine, std::move(name), std::move(xs), std::move(ys));
}
Series& Plot::scatter(std::string name, std::vector<double> xs, std::vector<double> ys) {
  return add(*this, Series::Kind::kScatter, std::move(name), std::move(xs), std::move(ys));
}
Series& Plot::markers(std::string name, std::vector<double> xs, std::vector<double> ys, Marker marker) {
  Series& s = add(*this, Series::Kind::kMarkers, std::move(name), std::move(xs), std::move(ys));
  s.marker = marker;
  return s;
}
namespace {
RefLine& add_ref(Plot& p, RefLine::Kind kind, double x0, double y0, double x1, double y1, std::string name) {
  RefLine r;
  r.kind = kind, r.x0 = x0, r.y0 = y0, r.x1 = x1, r.y1 = y1, r.name = std::move(name);
  p.ref_lines.push_back(std::move(r));
  return p.ref_lines.back();
}
}  // namespace

RefLine& Plot::hline(double y0, std::string name) {
  return add_ref(*this, RefLine::Kind::kHorizontal, 0.0, y0, 0.0, 0.0, std::move(name));
}
RefLine& Plot::vline(double x0, std::string name) {
  return add_ref(*this, RefLine::Kind::kVertical, x0, 0.0, 0.0, 0.0, std::move(name));
}
RefLine& Plot::through(double x0, double y0, double x1, double y1, std::string name) {
  return add_ref(*this, RefLine::Kind::kThrough, x0, y0, x1, y1, std::move(name));
}

std::optional<PixelPos> PlotLayout::to_pixel(double xv, double yv) const {
  const double ax = x.to_axis(xv), ay = y.to_axis(yv);
  if (!std::isfinite(ax) || !std::isfinite(ay)) return std::nullopt;
  return view.to_pixel(ax, ay);
}

// [SECTION] layout
namespace {
std::vector<Tick> ticks_for(const AxisRange& r, int target, double min_step) {
  return r.scale == Scale::kLog ? log_ticks(r.lo, r.hi, target) : linear_ticks(r.lo, r.hi, target, min_step);
}
bool overlaps(const PixelRect& a, const PixelRect& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}
double tick_text(const PlotLayout& l) {
  return 0.85 * l.text_size;
}
double tick_length(const PlotLayout& l) {
  return 0.4 * l.text_size;
}
}  // namespace

PlotLayout Plot::layout(const Canvas& canvas, const PixelRect& area) const {
  PlotLayout l;
  l.area = area;
  l.unit = std::max(std::min(area.width(), 1.33 * area.height()), 1.0) / 1000.0;
  l.text_size = std::clamp(22.0 * l.unit, 9.0, 120.0);

  // Ranges: every finite data value; horizontal and vertical reference lines count as data.
  std::vector<double> xs, ys;
  for (const Series& s : series) {
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
  }
  for (const RefLine& r : ref_lines) {
    if (r.kind == RefLine::Kind::kHorizontal) ys.push_back(r.y0);
    if (r.kind == RefLine::Kind::kVertical) xs.push_back(r.x0);
  }
  l.x = fit_axis(x, xs);
  l.y = fit_axis(y, ys);

  const double s = l.text_size, ts = tick_text(l), pad = 0.5 * s;
  l.y_ticks = ticks_for(l.y, std::clamp(static_cast<int>(area.height() / (3.2 * s)), 3, 8), y.min_step);
  double ytw = 0.0;
  for (const Tick& t : l.y_ticks) ytw = std::max(ytw, canvas.text_size(t.label, ts).x);
  const double left = pad + (y.label.empty() ? 0.0 : s + pad) + ytw + pad + tick_length(l);
  const double bottom = tick_length(l) + pad + ts + (x.label.empty() ? 0.0 : pad + s) + pad;
  const double top = title.empty() ? 1.2 * s : 2.4 * s;
  l.box = {area.x0 + left, area.y0 + top, area.x1 - 1.6 * s, area.y1 - bottom};
  // x ticks: as many as fit with a label's width of space between labels.
  for (int target = std::clamp(static_cast<int>(l.box.width() / (5.0 * s)), 3, 10); target >= 2; --target) {
    l.x_ticks = ticks_for(l.x, target, x.min_step);
    double widths = 0.0;
    for (const Tick& t : l.x_ticks) widths += canvas.text_size(t.label, ts).x;
    if (2.0 * widths < l.box.width()) break;
  }
  l.view = View::stretch(l.x.to_axis(l.x.lo), l.y.to_axis(l.y.lo), l.x.to_axis(l.x.hi), l.y.to_axis(l.y.hi),
                         l.box);

  // Point labels: each on the first side of its point where it covers no label placed before it
  // and stays inside the axes box; a label with no such side is not drawn (the CSV keeps it).
  const double label_size = 0.75 * l.text_size;
  for (const Series& sr : series) {
    const std::size_t n = std::min({sr.x.size(), sr.y.size(), sr.labels.size()});
    for (std::size_t k = 0; k < n; ++k) {
      if (sr.labels[k].empty()) continue;
      const auto p = l.to_pixel(sr.x[k], sr.y[k]);
      if (!p || !l.box.contains(*p)) continue;
      const double off = 0.6 * sr.size * l.unit + 2.0;
      const PixelPos ext = canvas.text_size(sr.labels[k], label_size);
      PlacedLabel best;
      bool placed = false;  // best: the first free side
      for (int side = 0; side < 4 && !placed; ++side) {
        const bool right = side == 0 || side == 1, up = side == 0 || side == 2;
        PlacedLabel c;
        c.text = sr.labels[k], c.size = label_size;
        c.anchor = {p->x + (right ? off : -off), p->y + (up ? -off : off)};
        c.h = right ? Align::kStart : Align::kEnd;
        c.v = up ? Align::kEnd : Align::kStart;
        c.box = {right ? c.anchor.x : c.anchor.x - ext.x, up ? c.anchor.y - ext.y : c.anchor.y,
                 right ? c.anchor.x + ext.x : c.anchor.x, up ? c.anchor.y : c.anchor.y + ext.y};
        const bool inside =
            c.box.x0 >= l.box.x0 && c.box.x1 <= l.box.x1 && c.box.y0 >= l.box.y0 && c.box.y1 <= l.box.y1;
        const bool free = std::none_of(l.labels.begin(), l.labels.end(),
                                       [&](const PlacedLabel& q) { return overlaps(q.box, c.box); });
        if (inside && free) best = c, placed = true;
      }
      if (placed) l.labels.push_back(best);  // no free side: left out rather than drawn over another
    }
  }
  return l;
}

// [SECTION] drawing
namespace {

Color series_color(const Plot& p, std::size_t k, const Palette& pal) {
  return p.series[k].color ? *p.series[k].color : pal.series[k % pal.series.size()];
}

void draw_marker(Canvas& c, PixelPos p, Marker m, double d, Color fill, Color edge, double edge_width) {
  const double r = 0.5 * d;
  switch (m) {
    case Marker::kCircle:
      c.fill_circle(p, r, fill);
      c.circle(p, r, edge, edge_width);
      break;
    case Marker::kSquare: {
      const double h = 0.886 * r;  // same area as the circle
      const PixelPos q[4] = {{p.x - h, p.y - h}, {p.x + h, p.y - h}, {p.x + h, p.y + h}, {p.x - h, p.y + h}};
      c.fill_convex(q, fill);
      c.polyline(q, edge, edge_width, true);
      break;
    }
    case Marker::kTriangle: {
      const double h = 1.2 * r;
      const PixelPos q[3] = {
          {p.x, p.y - h}, {p.x + 0.866 * h, p.y + 0.5 * h}, {p.x - 0.866 * h, p.y + 0.5 * h}};
      c.fill_convex(q, fill);
      c.polyline(q, edge, edge_width, true);
      break;
    }
    case Marker::kDiamond: {
      const double h = 1.15 * r;
      const PixelPos q[4] = {{p.x, p.y - h}, {p.x + h, p.y}, {p.x, p.y + h}, {p.x - h, p.y}};
      c.fill_convex(q, fill);
      c.polyline(q, edge, edge_width, true);
      break;
    }
    case Marker::kCross:
      c.line({p.x - r, p.y - r}, {p.x + r, p.y + r}, fill, 1.5 * edge_width);
      c.line({p.x - r, p.y + r}, {p.x + r, p.y - r}, fill, 1.5 * edge_width);
      break;
    case Marker::kPlus:
      c.line({p.x - r, p.y}, {p.x + r, p.y}, fill, 1.5 * edge_width);
      c.line({p.x, p.y - r}, {p.x, p.y + r}, fill, 1.5 * edge_width);
      break;
  }
}

// The part of the line through p + t·d (axis space) inside [x0, x1] × [y0, y1] (Liang–Barsky).
bool clip_line(double px, double py, double dx, double dy, double x0, double y0, double x1, double y1,
               double& t0, double& t1) {
  t0 = -1e300, t1 = 1e300;
  const double p[4] = {-dx, dx, -dy, dy}, q[4] = {px - x0, x1 - px, py - y0, y1 - py};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
  }
  return t0 < t1;
}

// A polyline stroked with a dash pattern (on, off, on, off, … in px), which goes on from `state`
// across calls: a line broken at a turn keeps its rhythm. Each dash is one polyline of its own, so
// that it bends with the data within it.
struct DashState {
  int k = 0;           // the pattern entry being drawn (even: on)
  double left = -1.0;  // px left of it (< 0: not started)
};

std::vector<double> dash_pattern(Dash d, double width) {
  const double w = std::max(width, 1.0);
  switch (d) {
    case Dash::kSolid:
      return {};
    case Dash::kDashed:
      return {6.0 * w, 3.5 * w};
    case Dash::kDotted:
      return {1.2 * w, 2.5 * w};
    case Dash::kDashDot:
      return {6.0 * w, 2.5 * w, 1.2 * w, 2.5 * w};
  }
  return {};
}

// The part of the segment from a to b inside `box`, as the fractions t0 ≤ t1 of it; false when it
// misses the box (or is not finite).
bool clip_segment(PixelPos a, PixelPos b, const PixelRect& box, double& t0, double& t1) {
  if (!std::isfinite(a.x + a.y + b.x + b.y)) return false;
  if (!clip_line(a.x, a.y, b.x - a.x, b.y - a.y, box.x0, box.y0, box.x1, box.y1, t0, t1)) return false;
  t0 = std::max(t0, 0.0), t1 = std::min(t1, 1.0);
  return t0 < t1;
}

// Dashes only within `clip` (the axes box, a line width around it): a segment reaching far beyond
// it (a point off fixed axes) advances the pattern by the length outside without making a dash of
// it, which took time and memory in proportion to that length (a point at 1e6 px did not finish).
void dashed_polyline(Canvas& c, std::span<const PixelPos> pts, Color col, double width,
                     const std::vector<double>& pattern, DashState& st, const PixelRect& clip) {
  if (pts.size() < 2) return;
  if (st.left < 0.0) st.k = 0, st.left = pattern[0];
  double period = 0.0;
  for (const double p : pattern) period += p;
  std::vector<PixelPos> on;  // the dash being drawn, while the pattern is on (st.k even)
  const auto flush = [&] {
    if (on.size() >= 2) c.polyline(on, col, width, false);
    on.clear();
  };
  const auto next_entry = [&] {
    st.k = (st.k + 1) % static_cast<int>(pattern.size());
    st.left = pattern[static_cast<std::size_t>(st.k)];
  };
  // Along the pattern by d px without drawing (outside the box).
  const auto skip = [&](double d) {
    flush();
    d = std::fmod(d, period);
    while (d > st.left) d -= st.left, next_entry();
    st.left -= d;
  };
  // Along the visible segment from a to b, drawing the pattern's on entries.
  const auto draw = [&](PixelPos a, PixelPos b) {
    if (st.k % 2 == 0 && on.empty()) on.push_back(a);
    double len = std::hypot(b.x - a.x, b.y - a.y);
    while (len > st.left) {
      // The pattern's entry ends inside this segment.
      const double t = st.left / len;
      const PixelPos m{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
      on.push_back(m);
      if (st.k % 2 == 0) flush();  // a dash ends at m; else the next one starts there
      len -= st.left;
      a = m;
      next_entry();
    }
    st.left -= len;
    if (st.k % 2 == 0) on.push_back(b);
  };
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const PixelPos a = pts[i - 1], b = pts[i];
    double t0 = 0.0, t1 = 0.0;
    if (!clip_segment(a, b, clip, t0, t1)) {
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      if (std::isfinite(len))
        skip(len);
      else
        flush();
      continue;
    }
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const PixelPos a1{a.x + t0 * (b.x - a.x), a.y + t0 * (b.y - a.y)};
    const PixelPos b1{a.x + t1 * (b.x - a.x), a.y + t1 * (b.y - a.y)};
    if (t0 > 0.0) skip(t0 * len);
    draw(a1, b1);
    if (t1 < 1.0) skip((1.0 - t1) * len);
  }
  flush();
}

// A segment, solid or dashed: dashes of `dash` px, 0.7 of that apart, from a (a reference line's).
void segment(Canvas& c, PixelPos a, PixelPos b, Color col, double width, bool dashed, double dash) {
  if (!dashed) return c.line(a, b, col, width);
  if (!(std::hypot(b.x - a.x, b.y - a.y) > 0.0)) return;
  DashState st;
  const PixelPos ends[2] = {a, b};
  const PixelRect around{std::min(a.x, b.x) - 1.0, std::min(a.y, b.y) - 1.0, std::max(a.x, b.x) + 1.0,
                         std::max(a.y, b.y) + 1.0};
  dashed_polyline(c, ends, col, width, {dash, 0.7 * dash}, st, around);
}

void draw_ref_line(Canvas& c, const PlotLayout& l, const RefLine& r, Color col) {
  const double ax0 = l.x.to_axis(l.x.lo), ax1 = l.x.to_axis(l.x.hi);
  const double ay0 = l.y.to_axis(l.y.lo), ay1 = l.y.to_axis(l.y.hi);
  double px = 0, py = 0, dx = 0, dy = 0;
  switch (r.kind) {
    case RefLine::Kind::kHorizontal:
      px = ax0, py = l.y.to_axis(r.y0), dx = 1.0;
      break;
    case RefLine::Kind::kVertical:
      px = l.x.to_axis(r.x0), py = ay0, dy = 1.0;
      break;
    case RefLine::Kind::kThrough:
      px = l.x.to_axis(r.x0), py = l.y.to_axis(r.y0);
      dx = l.x.to_axis(r.x1) - px, dy = l.y.to_axis(r.y1) - py;
      break;
  }
  double t0 = 0, t1 = 0;
  if (!std::isfinite(px + py + dx + dy) || (dx == 0.0 && dy == 0.0)) return;
  if (!clip_line(px, py, dx, dy, ax0, ay0, ax1, ay1, t0, t1)) return;
  if (r.kind == RefLine::Kind::kThrough && r.ray) {
    t0 = std::max(t0, 0.0);
    if (!(t1 > t0)) return;
  }
  segment(c, l.view.to_pixel(px + t0 * dx, py + t0 * dy), l.view.to_pixel(px + t1 * dx, py + t1 * dy), col,
          r.width * l.unit, r.dashed, 0.5 * l.text_size);
}

void draw_series(Canvas& c, const PlotLayout& l, const Series& s, Color col, const Palette& pal) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  if (s.kind == Series::Kind::kLine) {
    // Polylines broken where a point cannot be shown, and at sharp turns: ImGui joins two segments
    // by the mean of their normals, which at a turn back (a load reversal, say) shoots a spike
    // out several widths past the data. There the line ends and starts again, and a dot of its
    // width fills the joint. Points within a quarter pixel of the last one kept add nothing.
    std::vector<PixelPos> run;
    const double width = s.width * l.unit;
    const std::vector<double> pattern = dash_pattern(s.dash, width);
    const PixelRect clip{l.box.x0 - width, l.box.y0 - width, l.box.x1 + width, l.box.y1 + width};
    DashState dash;
    const auto flush = [&] {
      if (run.size() >= 2) {
        if (pattern.empty())
          c.polyline(run, col, width, false);
        else
          dashed_polyline(c, run, col, width, pattern, dash, clip);
      }
      run.clear();
    };
    for (std::size_t k = 0; k < n; ++k) {
      const auto p = l.to_pixel(s.x[k], s.y[k]);
      if (!p) {
        flush();
        continue;
      }
      if (!run.empty()) {
        const PixelPos& b = run.back();
        const double dx = p->x - b.x, dy = p->y - b.y;
        if (dx * dx + dy * dy < 0.0625) continue;
        if (run.size() >= 2) {
          const PixelPos& a = run[run.size() - 2];
          const double ux = b.x - a.x, uy = b.y - a.y;
          const double cosine = (ux * dx + uy * dy) / std::sqrt((ux * ux + uy * uy) * (dx * dx + dy * dy));
          if (cosine < -0.3) {  // a turn by more than about 107°
            const PixelPos joint = b;
            flush();
            // (A dashed line's joint only where its pattern is drawing.)
            if (width > 1.5 && (pattern.empty() || dash.k % 2 == 0)) c.fill_circle(joint, 0.5 * width, col);
            run.push_back(joint);
          }
        }
      }
      run.push_back(*p);
    }
    flush();
    if (!s.points) return;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const auto p = l.to_pixel(s.x[k], s.y[k]);
    if (!p) continue;
    if (s.kind == Series::Kind::kScatter)
      c.fill_circle(*p, 0.25 * s.size * l.unit, col.with_alpha(0.75));
    else
      draw_marker(c, *p, s.marker, s.size * l.unit, col, pal.foreground,
                  std::max(1.0, 0.5 * s.width * l.unit));
  }
}

void draw_point_labels(Canvas& c, const PlotLayout& l, const Palette& pal) {
  for (const PlacedLabel& q : l.labels) c.text(q.anchor, q.text, pal.foreground, q.size, q.h, q.v);
}

void draw_axes(Canvas& c, const Plot& p, const PlotLayout& l, const Palette& pal) {
  const double lw = std::max(1.0, 1.2 * l.unit), ts = tick_text(l), tl = tick_length(l), s = l.text_size;
  const PixelRect& b = l.box;
  for (const Tick& t : l.x_ticks) {
    const double px = l.view.to_pixel(l.x.to_axis(t.value), 0.0).x;
    c.line({px, b.y1}, {px, b.y1 + (t.major ? tl : 0.55 * tl)}, pal.foreground, lw);
    if (!t.label.empty())
      c.text({px, b.y1 + tl + 0.3 * s}, t.label, pal.foreground, ts, Align::kCenter, Align::kStart);
  }
  for (const Tick& t : l.y_ticks) {
    const double py = l.view.to_pixel(0.0, l.y.to_axis(t.value)).y;
    c.line({b.x0 - (t.major ? tl : 0.55 * tl), py}, {b.x0, py}, pal.foreground, lw);
    if (!t.label.empty())
      c.text({b.x0 - tl - 0.3 * s, py}, t.label, pal.foreground, ts, Align::kEnd, Align::kCenter);
  }
  c.rect(b, pal.foreground, lw);
  if (!p.x.label.empty())
    c.text({0.5 * (b.x0 + b.x1), l.area.y1 - 0.5 * s}, p.x.label, pal.foreground, s, Align::kCenter,
           Align::kEnd);
  if (!p.y.label.empty())
    c.text({l.area.x0 + 0.5 * s, 0.5 * (b.y0 + b.y1)}, p.y.label, pal.foreground, s, Align::kCenter,
           Align::kStart, 0.5 * std::numbers::pi);
  if (!p.title.empty())
    c.text({0.5 * (b.x0 + b.x1), l.area.y0 + 0.6 * s}, p.title, pal.foreground, 1.15 * s, Align::kCenter,
           Align::kStart);
}

struct LegendEntry {
  std::string name;
  Color color;
  const Series* series = nullptr;  // null: a reference line
  const RefLine* ref = nullptr;
};

void draw_legend(Canvas& c, const Plot& p, const PlotLayout& l, const Palette& pal) {
  std::vector<LegendEntry> entries;
  for (std::size_t k = 0; k < p.series.size(); ++k)
    if (!p.series[k].name.empty())
      entries.push_back({p.series[k].name, series_color(p, k, pal), &p.series[k], nullptr});
  for (const RefLine& r : p.ref_lines)
    if (!r.name.empty()) entries.push_back({r.name, r.color.value_or(pal.muted), nullptr, &r});
  if (entries.empty() || p.legend == LegendPos::kNone) return;
  const double ts = tick_text(l), row = 1.45 * ts, pad = 0.5 * ts, sample = 2.2 * ts;
  double wmax = 0.0;
  for (const LegendEntry& e : entries) wmax = std::max(wmax, c.text_size(e.name, ts).x);
  const double w = pad + sample + pad + wmax + pad,
               h = 2 * pad + row * static_cast<double>(entries.size()) - 0.45 * ts;
  const double inset = 0.6 * l.text_size;
  const PixelRect& b = l.box;
  const auto at = [&](LegendPos pos) -> PixelRect {
    const bool right = pos == LegendPos::kTopRight || pos == LegendPos::kBottomRight;
    const bool top = pos == LegendPos::kTopRight || pos == LegendPos::kTopLeft;
    const double x0 = right ? b.x1 - inset - w : b.x0 + inset, y0 = top ? b.y0 + inset : b.y1 - inset - h;
    return {x0, y0, x0 + w, y0 + h};
  };
  LegendPos pos = p.legend;
  if (pos == LegendPos::kAuto) {
    // The corner that hides the fewest data points.
    std::size_t best = SIZE_MAX;
    for (LegendPos cand :
         {LegendPos::kTopRight, LegendPos::kTopLeft, LegendPos::kBottomRight, LegendPos::kBottomLeft}) {
      const PixelRect r = at(cand);
      std::size_t hidden = 0;
      for (const Series& s : p.series)
        for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k)
          if (const auto q = l.to_pixel(s.x[k], s.y[k]); q && r.contains(*q)) ++hidden;
      if (hidden < best) best = hidden, pos = cand;
    }
  }
  const PixelRect r = at(pos);
  c.fill_rect(r, pal.background.with_alpha(0.88));
  c.rect(r, pal.grid, std::max(1.0, l.unit));
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const LegendEntry& e = entries[k];
    const double cy = r.y0 + pad + row * static_cast<double>(k) + 0.5 * ts;
    const PixelPos a{r.x0 + pad, cy}, z{r.x0 + pad + sample, cy};
    if (e.ref) {
      segment(c, a, z, e.color, e.ref->width * l.unit, e.ref->dashed, 0.5 * l.text_size);
    } else if (e.series->kind == Series::Kind::kLine) {
      const double width = e.series->width * l.unit;
      const std::vector<double> pattern = dash_pattern(e.series->dash, width);
      if (pattern.empty()) {
        c.line(a, z, e.color, width);
      } else {
        DashState st;
        const PixelPos ends[2] = {a, z};
        dashed_polyline(c, ends, e.color, width, pattern, st, r);
      }
      if (e.series->points)
        draw_marker(c, {0.5 * (a.x + z.x), cy}, e.series->marker, e.series->size * l.unit, e.color,
                    pal.foreground, std::max(1.0, 0.5 * e.series->width * l.unit));
    } else if (e.series->kind == Series::Kind::kScatter) {
      c.fill_circle({0.5 * (a.x + z.x), cy}, std::max(2.0, 0.25 * e.series->size * l.unit),
                    e.color.with_alpha(0.75));
    } else {
      draw_marker(c, {0.5 * (a.x + z.x), cy}, e.series->marker, e.series->size * l.unit, e.color,
                  pal.foreground, std::max(1.0, 0.5 * e.series->width * l.unit));
    }
    c.text({z.x + pad, cy}, e.name, pal.foreground, ts, Align::kStart, Align::kCenter);
  }
}

}  // namespace

void Plot::draw(Canvas& canvas, const PixelRect& area) const {
  const Palette& pal = canvas.colors();
  const PlotLayout l = layout(canvas, area);
  canvas.push_clip(l.box);
  for (const Tick& t : l.x_ticks) {
    if (!t.major) continue;
    const double px = l.view.to_pixel(l.x.to_axis(t.value), 0.0).x;
    canvas.line({px, l.box.y0}, {px, l.box.y1}, pal.grid, std::max(1.0, l.unit));
  }
  for (const Tick& t : l.y_ticks) {
    if (!t.major) continue;
    const double py = l.view.to_pixel(0.0, l.y.to_axis(t.value)).y;
    canvas.line({l.box.x0, py}, {l.box.x1, py}, pal.grid, std::max(1.0, l.unit));
  }
  for (const RefLine& r : ref_lines) draw_ref_line(canvas, l, r, r.color.value_or(pal.muted));
  for (std::size_t k = 0; k < series.size(); ++k)
    draw_series(canvas, l, series[k], series_color(*this, k, pal), pal);
  canvas.pop_clip();
  draw_point_labels(canvas, l, pal);
  draw_axes(canvas, *this, l, pal);
  draw_legend(canvas, *this, l, pal);
}

Image Plot::render(Canvas& canvas) const {
  canvas.begin();
  draw(canvas, canvas.bounds());
  return canvas.end();
}

}  // namespace ratchet::render
