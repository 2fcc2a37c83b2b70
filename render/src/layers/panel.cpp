// The frame's layout and its side panel: the HUD (only the readings the frame knows), a key of
// the layers shown, the colour bar of the grain fill and a scale bar.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "layers_impl.h"
#include "ratchet/render/colormap.h"
#include "ratchet/render/plot.h"

namespace ratchet::render {

namespace {
bool has_panel(const Layers& l) {
  return l.hud || l.scale_bar || (l.colour_bar && l.fill != GrainFill::kNone);
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

const char* fill_title(GrainFill f) {
  switch (f) {
    case GrainFill::kRotation:
      return "rotation (rad)";
    case GrainFill::kDisplacement:
      return "|displacement| (ℓ)";
    case GrainFill::kCoordination:
      return "coordination";
    case GrainFill::kMeanStress:
      return "mean stress (kₙ)";
    case GrainFill::kNone:
      break;
  }
  return "";
}
}  // namespace

FrameLayout frame_layout(const Canvas& canvas, const Frame& frame, const Layers& layers) {
  FrameLayout lay;
  const double w = canvas.width(), h = canvas.height();
  lay.text_size = std::clamp(std::min(h, 0.75 * w) / 46.0, 10.0, 160.0);
  const double m = std::round(0.025 * std::min(w, h));
  const bool with_panel = has_panel(layers);
  const double panel = with_panel ? std::max(12.0 * lay.text_size, 0.2 * w) : 0.0;  // panel and its gap
  auto b = layers.view_bounds.value_or(frame.bounds());
  if (!layers.view_bounds && layers.view_at_least) {
    const auto& m = *layers.view_at_least;
    b = {std::min(b[0], m[0]), std::min(b[1], m[1]), std::max(b[2], m[2]), std::max(b[3], m[3])};
  }
  const double band = layers.walls ? kWallBand : 0.0;
  const double x0 = b[0] - band, y0 = b[1] - band, x1 = b[2] + band, y1 = b[3] + band;
  // The scale that fits the box beside the panel; then the box and the panel, side by side, are
  // centred together (on a wide canvas the spare width goes to both sides, not between them).
  const PixelRect room{m, m, std::max(m + 1.0, w - panel - m), h - m};
  const double used = (x1 - x0) * View::fit(x0, y0, x1, y1, room).scale_x();
  const double left = std::max(m, 0.5 * (w - used - panel));
  lay.world = {left, m, std::max(left + 1.0, std::min(left + used, room.x1 + (left - m))), h - m};
  lay.panel =
      with_panel ? PixelRect{lay.world.x1 + m, m, lay.world.x1 + panel, h - m} : PixelRect{w, m, w, h - m};
  lay.view = View::fit(x0, y0, x1, y1, lay.world);
  const PixelPos lo = lay.view.to_pixel(x0, y1), hi = lay.view.to_pixel(x1, y0);
  lay.box = {std::floor(lo.x), std::floor(lo.y), std::ceil(hi.x), std::ceil(hi.y)};
  return lay;
}

namespace {

// HUD lines: what is known of this frame, nothing else.
std::vector<std::string> hud_lines(const Frame& f) {
  std::vector<std::string> out;
  const FrameHud& h = f.hud;
  if (!h.stage.empty()) out.push_back("stage: " + h.stage);
  if (h.cycle >= 0) out.push_back("cycle " + std::to_string(h.cycle));
  if (std::isfinite(h.t_over_t0)) out.push_back("t/t₀ = " + fmt("%.3f", h.t_over_t0));
  if (std::isfinite(h.sigma1_over_p0)) out.push_back("σ₁/p₀ = " + fmt("%.4f", h.sigma1_over_p0));
  if (std::isfinite(h.gamma)) out.push_back("γ = " + fmt("%.4g", h.gamma));
  if (std::isfinite(h.phi)) out.push_back("Φ = " + fmt("%.4f", h.phi));
  out.push_back("step " + std::to_string(f.step) + ", t = " + fmt("%.6g", f.time) + " t_s");
  return out;
}

struct Cursor {
  double y;
};

// Panel text, shrunk to fit the panel's width.
void panel_text(Canvas& c, const FrameLayout& lay, PixelPos at, const std::string& text, Color col,
                double size, Align v = Align::kStart) {
  const double w = c.text_size(text, size).x, room = lay.panel.x1 - at.x;
  if (w > room && w > 0.0) size *= room / w;
  c.text(at, text, col, size, Align::kStart, v);
}

void draw_hud(Canvas& c, const Frame& f, const FrameLayout& lay, Cursor& at) {
  const Palette& pal = c.colors();
  const double s = lay.text_size;
  for (const std::string& line : hud_lines(f)) {
    panel_text(c, lay, {lay.panel.x0, at.y}, line, pal.foreground, s);
    at.y += 1.35 * s;
  }
  int sliding = 0, gg = 0;
  for (const FrameContact& k : f.contacts) sliding += k.sliding, gg += k.wall < 0;
  // Two lines: one would shrink to fit the panel. The contacts counted are the grain–grain ones.
  panel_text(c, lay, {lay.panel.x0, at.y},
             std::to_string(f.grains.size()) + (f.grains.size() == 1 ? " grain" : " grains"), pal.muted,
             0.8 * s);
  at.y += 1.1 * s;
  // Without friction no contact slides: the count would always be 0.
  const std::string counts = std::to_string(gg) + " grain-grain contacts" +
                             (f.friction ? ", " + std::to_string(sliding) + " sliding" : "");
  panel_text(c, lay, {lay.panel.x0, at.y}, counts, pal.muted, 0.8 * s);
  at.y += 1.9 * s;
}

// One line of the key: a sample of the layer and what it means.
void draw_key(Canvas& c, const Frame& f, const Layers& layers, const FrameLayout& lay, Cursor& at) {
  const Palette& pal = c.colors();
  const double s = 0.8 * lay.text_size, sample = 2.2 * s, x0 = lay.panel.x0, tx = x0 + sample + 0.6 * s;
  const auto row = [&](const std::string& text) {
    panel_text(c, lay, {tx, at.y}, text, pal.foreground, s, Align::kCenter);
    at.y += 1.5 * s;
  };
  const double nominal = std::min(layers.force_width * lay.view.to_pixels(1.0), 0.6 * s);
  if (layers.forces && !f.contacts.empty()) {
    c.line({x0, at.y}, {x0 + sample, at.y}, pal.force, std::max(1.0, nominal));
    row("force chain, width ∝ |fₙ|");
    // The scale: which force is drawn how wide (fixed over a rendered sequence; else this frame's
    // mean), and the cap.
    const double ref = layers.force_reference.value_or(mean_normal_force(f));
    if (ref > 0.0) {
      panel_text(c, lay, {tx, at.y - 0.35 * s},
                 fmt("%g", layers.force_width) + " ℓ at |fₙ| = " + fmt("%.2g", ref) + " kₙℓ, at most " +
                     fmt("%g", kMaxForceWidth) + "×",
                 pal.muted, 0.8 * s, Align::kCenter);
      at.y += 1.0 * s;
    }
  }
  if (layers.sliding && f.friction) {
    const double r = std::min(sliding_marker_radius(lay), 0.45 * s);
    c.fill_circle({x0 + 0.5 * sample, at.y}, r, pal.sliding);
    row("sliding contact");
  }
  const bool arrows = std::any_of(f.contacts.begin(), f.contacts.end(),
                                  [](const FrameContact& k) { return std::isfinite(k.dxi_cycle); });
  if (layers.ratchet && arrows) {
    draw_arrow(c, {x0, at.y}, {x0 + sample, at.y}, pal.arrow, std::min(arrow_width(lay), 0.2 * s));
    row("u = " + fmt("%g", layers.ratchet_gain) + " Δξ per cycle");
  }
  if (layers.strain_set && !f.strain_set.empty()) {
    c.rect({x0 + 0.2 * sample, at.y - 0.4 * s, x0 + 0.8 * sample, at.y + 0.4 * s}, pal.strain_set, 2.0);
    row("strain set");
  }
  at.y += 0.6 * lay.text_size;
}

void draw_colour_bar(Canvas& c, const Frame& f, const Layers& layers, const FrameLayout& lay, Cursor& at,
                     double bottom) {
  const Palette& pal = c.colors();
  const double s = lay.text_size;
  const std::vector<double> values = grain_values(f, layers.fill);
  const auto range = fill_range(values, layers.fill, layers);
  panel_text(c, lay, {lay.panel.x0, at.y}, fill_title(layers.fill), pal.foreground, s);
  at.y += 1.6 * s;
  // Displacement and rotation are changes: since what.
  const bool change = layers.fill == GrainFill::kRotation || layers.fill == GrainFill::kDisplacement;
  if (change && !f.hud.reference.empty()) {
    panel_text(c, lay, {lay.panel.x0, at.y - 0.5 * s}, "since " + f.hud.reference, pal.muted, 0.75 * s);
    at.y += 0.9 * s;
  }
  const double cap = 0.9 * s;  // room for the "beyond the range" triangles
  const PixelRect bar{lay.panel.x0, at.y + cap, lay.panel.x0 + 1.2 * s,
                      std::max(at.y + cap + 2.0 * s, bottom - cap)};
  // The gradient as stacked bands (linear in sRGB between colormap samples, bottom = low).
  constexpr int kBands = 48;
  for (int k = 0; k < kBands; ++k) {
    const double y1 = bar.y1 - bar.height() * k / kBands, y0 = bar.y1 - bar.height() * (k + 1) / kBands;
    const Color lo = fill_color(layers.fill, range.first + (range.second - range.first) * k / kBands, range);
    const Color hi =
        fill_color(layers.fill, range.first + (range.second - range.first) * (k + 1) / kBands, range);
    c.fill_rect_gradient({bar.x0, y0, bar.x1, y1 + 0.5}, hi, lo);
  }
  c.rect(bar, pal.foreground, 1.0);
  // Values beyond the range: a triangle in the end colour, as matplotlib's "extend".
  bool above = false, below = false;
  for (double v : values) above |= v > range.second, below |= v < range.first;
  const double mid = 0.5 * (bar.x0 + bar.x1);
  if (above)
    c.fill_triangle({bar.x0, bar.y0}, {bar.x1, bar.y0}, {mid, bar.y0 - cap},
                    fill_color(layers.fill, range.second, range));
  if (below)
    c.fill_triangle({bar.x0, bar.y1}, {mid, bar.y1 + cap}, {bar.x1, bar.y1},
                    fill_color(layers.fill, range.first, range));
  // Ticks.
  const double span = range.second - range.first;
  if (!(span > 0.0)) return;
  for (const Tick& t : linear_ticks(range.first, range.second,
                                    std::clamp(static_cast<int>(bar.height() / (2.5 * s)), 2, 8))) {
    const double y = bar.y1 - bar.height() * (t.value - range.first) / span;
    c.line({bar.x1, y}, {bar.x1 + 0.35 * s, y}, pal.foreground, 1.0);
    c.text({bar.x1 + 0.55 * s, y}, t.label, pal.foreground, 0.8 * s, Align::kStart, Align::kCenter);
  }
}

void draw_scale_bar(Canvas& c, const FrameLayout& lay) {
  const Palette& pal = c.colors();
  const double s = lay.text_size;
  const double ppl = lay.view.to_pixels(1.0);  // px per ℓ
  if (!(ppl > 0.0)) return;
  // The longest 1-2-5 length that fits in 60 % of the panel width.
  const double target = 0.6 * lay.panel.width() / ppl;
  double len = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * len <= target) {
      len *= m;
      break;
    }
  const double y = lay.panel.y1 - 0.4 * s, x0 = lay.panel.x0, x1 = x0 + len * ppl;
  const double lw = std::max(2.0, 0.12 * s);
  c.line({x0, y}, {x1, y}, pal.foreground, lw);
  c.line({x0, y - 0.4 * s}, {x0, y + 0.01}, pal.foreground, lw);
  c.line({x1, y - 0.4 * s}, {x1, y + 0.01}, pal.foreground, lw);
  c.text({0.5 * (x0 + x1), y - 0.6 * s}, format_tick(len, len) + " ℓ", pal.foreground, s, Align::kCenter,
         Align::kEnd);
}

}  // namespace

void draw_panel(Canvas& c, const Frame& f, const Layers& layers, const FrameLayout& lay) {
  if (!has_panel(layers)) return;
  Cursor at{lay.panel.y0};
  if (layers.hud) {
    draw_hud(c, f, lay, at);
    draw_key(c, f, layers, lay, at);
  }
  // The colour bar needs its title, a note and a bar of a few text heights above the scale bar. On
  // a small frame without that room the scale bar gives way, then the colour bar: nothing is drawn
  // over anything else.
  const double s = lay.text_size, colour_bar_room = 1.6 * s + 0.9 * s + 1.8 * s + 3.0 * s;
  const bool fill = layers.colour_bar && layers.fill != GrainFill::kNone;
  bool scale = layers.scale_bar && lay.panel.y1 - 3.0 * s >= at.y;
  if (fill && scale && lay.panel.y1 - 3.0 * s - at.y < colour_bar_room) scale = false;
  const double bottom = scale ? lay.panel.y1 - 3.0 * s : lay.panel.y1;
  if (fill && bottom - at.y >= colour_bar_room) draw_colour_bar(c, f, layers, lay, at, bottom);
  if (scale) draw_scale_bar(c, lay);
}

}  // namespace ratchet::render
