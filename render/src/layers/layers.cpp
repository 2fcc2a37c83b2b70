// The world layers of a Frame: grains (fill, outline), the strain set, walls, force chains,
// sliding contacts and ratchet arrows. All world positions go through the layout's View.
#include "ratchet/render/layers.h"

#include <algorithm>
#include <cmath>

#include "layers_impl.h"
#include "ratchet/render/colormap.h"

namespace ratchet::render {

const char* to_string(GrainFill fill) {
  switch (fill) {
    case GrainFill::kNone:
      return "none";
    case GrainFill::kRotation:
      return "rotation";
    case GrainFill::kDisplacement:
      return "displacement";
    case GrainFill::kCoordination:
      return "coordination";
    case GrainFill::kMeanStress:
      return "mean stress";
  }
  return "?";
}

Layers Layers::all(GrainFill fill) {
  Layers l;
  l.fill = fill;
  l.ratchet = true;
  return l;
}

std::vector<double> grain_values(const Frame& frame, GrainFill fill) {
  std::vector<double> v;
  if (fill == GrainFill::kNone) return v;
  v.reserve(frame.grains.size());
  for (const FrameGrain& g : frame.grains) {
    switch (fill) {
      case GrainFill::kRotation:
        v.push_back(g.rotation);
        break;
      case GrainFill::kDisplacement:
        v.push_back(g.displacement.norm());
        break;
      case GrainFill::kCoordination:
        v.push_back(g.coordination);
        break;
      case GrainFill::kMeanStress:
        v.push_back(g.mean_stress);
        break;
      case GrainFill::kNone:
        break;
    }
  }
  return v;
}

std::pair<double, double> fill_range(const std::vector<double>& values, GrainFill fill,
                                     const Layers& layers) {
  if (layers.fill_range) return *layers.fill_range;
  std::vector<double> a;
  for (double x : values)
    if (std::isfinite(x)) a.push_back(fill == GrainFill::kRotation ? std::abs(x) : x);
  if (a.empty()) return {0.0, 1.0};
  std::sort(a.begin(), a.end());
  // The 99th percentile needs enough grains to mean anything: below 100, the maximum.
  const bool whole = fill == GrainFill::kCoordination || a.size() < 100;
  const double top = whole ? a.back() : a[static_cast<std::size_t>(0.99 * static_cast<double>(a.size() - 1))];
  const double m = top > 0.0 ? top : 1.0;
  if (fill == GrainFill::kRotation) return {-m, m};
  return {std::min(0.0, a.front()), m};
}

Color fill_color(GrainFill fill, double value, std::pair<double, double> range) {
  const double t = (value - range.first) / std::max(range.second - range.first, 1e-300);
  return colormap(fill == GrainFill::kRotation ? Colormap::kCoolWarm : Colormap::kViridis, t);
}

namespace {

// The polygon of grain i in pixels.
void grain_pixels(const Frame& frame, int i, const View& view, std::vector<PixelPos>& out) {
  out.clear();
  for (const Vec2& v : frame.vertices(i)) out.push_back(view.to_pixel(v));
}

void draw_grains(Canvas& c, const Frame& frame, const Layers& layers, const FrameLayout& lay) {
  const Palette& pal = c.colors();
  const std::vector<double> values = grain_values(frame, layers.fill);
  const auto range = fill_range(values, layers.fill, layers);
  const double outline = std::clamp(0.025 * lay.view.to_pixels(1.0), 0.75, 3.0);
  std::vector<PixelPos> px;
  for (int i = 0; i < static_cast<int>(frame.grains.size()); ++i) {
    grain_pixels(frame, i, lay.view, px);
    const Color fill =
        values.empty() ? pal.grain_fill : fill_color(layers.fill, values[static_cast<std::size_t>(i)], range);
    c.fill_convex(px, fill);
    c.polyline(px, pal.grain_outline, outline, true);
  }
  if (!layers.strain_set) return;
  for (int i : frame.strain_set) {
    if (i < 0 || i >= static_cast<int>(frame.grains.size())) continue;
    grain_pixels(frame, i, lay.view, px);
    c.polyline(px, pal.strain_set, 2.5 * outline, true);
  }
}

// A wall is the solid half-plane beyond its line: drawn as a band just outside the box.
void draw_walls(Canvas& c, const Frame& frame, const FrameLayout& lay) {
  const auto b = frame.bounds();
  const double band = kWallBand;
  const Color col = c.colors().wall;
  const auto box = [&](double x0, double y0, double x1, double y1) {
    const PixelPos p = lay.view.to_pixel(x0, y1), q = lay.view.to_pixel(x1, y0);  // top-left, bottom-right
    c.fill_rect({p.x, p.y, q.x, q.y}, col);
  };
  if (frame.walls[0]) box(b[0] - band, *frame.walls[0] - band, b[2] + band, *frame.walls[0]);  // bottom
  if (frame.walls[1]) box(b[0] - band, *frame.walls[1], b[2] + band, *frame.walls[1] + band);  // top
  if (frame.walls[2]) box(*frame.walls[2] - band, b[1] - band, *frame.walls[2], b[3] + band);  // left
  if (frame.walls[3]) box(*frame.walls[3], b[1] - band, *frame.walls[3] + band, b[3] + band);  // right
}

// A line of `width` pixels; below one pixel it is drawn one pixel wide with proportional alpha, so
// weak contacts fade instead of flickering. With `casing` (pass 0 of two), the line's casing
// instead: a margin of `casing` colour around it.
void force_line(Canvas& c, std::span<const PixelPos> path, Color col, double width, const Color* casing) {
  if (width < 1.0) {
    if (casing) return;  // a faint line has no casing
    col = col.with_alpha(col.a / 255.0 * width);
    width = 1.0;
  }
  if (casing)
    c.polyline(path, *casing, width + 2.0 * std::max(1.0, 0.15 * width), false);
  else
    c.polyline(path, col, width, false);
}

void draw_forces(Canvas& c, const Frame& frame, const Layers& layers, const FrameLayout& lay) {
  const double mean = layers.force_reference.value_or(mean_normal_force(frame));
  if (!(mean > 0.0)) return;
  const double nominal = layers.force_width * lay.view.to_pixels(1.0);  // px at the reference force
  const Color col = c.colors().force;
  // On filled grains the lines get casings in the background colour, all of them before any line
  // (a casing drawn over an earlier line would cut it where chains meet), so that they stand out
  // from fills near their own colour: the dark theme's light lines on the cool-warm map's light
  // middle.
  const Color background = c.colors().background;
  const bool cased = layers.grains && layers.fill != GrainFill::kNone;
  for (int pass = cased ? 0 : 1; pass < 2; ++pass) {
    const Color* casing = pass == 0 ? &background : nullptr;
    for (const FrameContact& k : frame.contacts) {
      const double w = std::min(nominal * std::abs(k.fn) / mean, kMaxForceWidth * nominal);
      if (w < kMinForceWidth) continue;
      const PixelPos ci = lay.view.to_pixel(frame.grains[static_cast<std::size_t>(k.i)].position);
      const PixelPos p = lay.view.to_pixel(k.point);
      if (k.wall >= 0 || k.j < 0) {
        const PixelPos seg[2] = {ci, p};
        force_line(c, seg, col, w, casing);
        continue;
      }
      const PixelPos cj = lay.view.to_pixel(frame.grains[static_cast<std::size_t>(k.j)].position);
      // A sharp turn at the contact point would give a long miter: draw the two halves apart then.
      const double turn = (p.x - ci.x) * (cj.x - p.x) + (p.y - ci.y) * (cj.y - p.y);
      if (turn >= 0.0) {
        const PixelPos path[3] = {ci, p, cj};
        force_line(c, path, col, w, casing);
      } else {
        const PixelPos a[2] = {ci, p}, b[2] = {p, cj};
        force_line(c, a, col, w, casing);
        force_line(c, b, col, w, casing);
      }
    }
  }
}

void draw_sliding(Canvas& c, const Frame& frame, const FrameLayout& lay) {
  const double r = sliding_marker_radius(lay), ppl = lay.view.to_pixels(1.0);
  const Palette& pal = c.colors();
  for (const FrameContact& k : frame.contacts) {
    if (!k.sliding) continue;
    // No larger than half the way to the nearest other contact point (down to 1.5 px), so that a
    // marker covers no other contact's point: a neighbour that does not slide would look as if it
    // did, and a sliding one could vanish under the next marker's ring.
    double nearest2 = HUGE_VAL;
    for (const FrameContact& o : frame.contacts)
      if (&o != &k) nearest2 = std::min(nearest2, (o.point - k.point).squaredNorm());
    const double rk = std::clamp(0.4 * std::sqrt(nearest2) * ppl, std::min(1.5, r), r);
    const PixelPos p = lay.view.to_pixel(k.point);
    c.fill_circle(p, rk, pal.sliding);
    c.circle(p, rk, pal.background, std::max(1.0, 0.25 * rk));
  }
}

void draw_ratchet(Canvas& c, const Frame& frame, const Layers& layers, const FrameLayout& lay) {
  const double width = arrow_width(lay);
  const Color col = c.colors().arrow;
  for (const FrameContact& k : frame.contacts) {
    if (!std::isfinite(k.dxi_cycle)) continue;
    const Vec2 u = layers.ratchet_gain * k.dxi_cycle * k.tangent();
    draw_arrow(c, lay.view.to_pixel(k.point), lay.view.to_pixel(k.point + u), col, width);
  }
}

}  // namespace

double mean_normal_force(const Frame& frame) {
  double sum = 0.0;
  int n = 0;
  for (const FrameContact& k : frame.contacts)
    if (k.wall < 0 && k.j >= 0) sum += std::abs(k.fn), ++n;
  if (n == 0)  // only wall contacts: their mean
    for (const FrameContact& k : frame.contacts) sum += std::abs(k.fn), ++n;
  return n > 0 ? sum / n : 0.0;
}

double sliding_marker_radius(const FrameLayout& lay) {
  return std::max(2.5, 0.11 * lay.view.to_pixels(1.0));
}
double arrow_width(const FrameLayout& lay) {
  return std::clamp(0.035 * lay.view.to_pixels(1.0), 1.0, 4.0);
}

void draw_arrow(Canvas& c, PixelPos from, PixelPos to, Color col, double width) {
  const double dx = to.x - from.x, dy = to.y - from.y;
  const double len = std::hypot(dx, dy);
  if (len < 1.0) return;  // under a pixel: nothing to see
  const double ux = dx / len, uy = dy / len;
  const double head = std::min(0.45 * len, std::max(5.0, 4.0 * width));
  const double half = 0.45 * head;
  const PixelPos base{to.x - head * ux, to.y - head * uy};
  // The shaft runs on under the head (hidden there), so no anti-aliased seam shows at the base.
  const double under = std::min(0.5 * head, len - head);
  c.line(from, {base.x + under * ux, base.y + under * uy}, col, width);
  c.fill_triangle(to, {base.x - half * uy, base.y + half * ux}, {base.x + half * uy, base.y - half * ux},
                  col);
}

void draw_frame(Canvas& canvas, const Frame& frame, const Layers& layers) {
  const FrameLayout lay = frame_layout(canvas, frame, layers);
  canvas.push_clip(lay.box);  // long arrows and markers stay inside the sample
  if (layers.grains) draw_grains(canvas, frame, layers, lay);
  if (layers.walls) draw_walls(canvas, frame, lay);
  if (layers.forces) draw_forces(canvas, frame, layers, lay);
  if (layers.sliding) draw_sliding(canvas, frame, lay);
  if (layers.ratchet) draw_ratchet(canvas, frame, layers, lay);
  canvas.pop_clip();
  draw_panel(canvas, frame, layers, lay);
}

Image render_frame(Canvas& canvas, const Frame& frame, const Layers& layers) {
  canvas.begin();
  draw_frame(canvas, frame, layers);
  return canvas.end();
}

}  // namespace ratchet::render
