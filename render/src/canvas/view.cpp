// View: world (ℓ, y up) → pixels (y down). Colours and themes.
#include <algorithm>
#include <cmath>

#include "ratchet/render/canvas.h"

namespace ratchet::render {

View View::fit(double xmin, double ymin, double xmax, double ymax, const PixelRect& area, double margin) {
  const PixelRect a = area.inset(margin);
  const double w = std::max(xmax - xmin, 1e-12), h = std::max(ymax - ymin, 1e-12);
  View v;
  v.sx_ = v.sy_ = std::max(std::min(a.width() / w, a.height() / h), 1e-12);
  // Centre the box in the area: the world centre goes to the area centre.
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  v.ox_ = 0.5 * (a.x0 + a.x1) - v.sx_ * cx;
  v.oy_ = 0.5 * (a.y0 + a.y1) + v.sy_ * cy;
  return v;
}

View View::stretch(double xmin, double ymin, double xmax, double ymax, const PixelRect& area) {
  View v;
  v.sx_ = area.width() / std::max(xmax - xmin, 1e-300);
  v.sy_ = area.height() / std::max(ymax - ymin, 1e-300);
  v.ox_ = area.x0 - v.sx_ * xmin;
  v.oy_ = area.y1 + v.sy_ * ymin;  // ymin at the bottom edge
  return v;
}

Color Color::with_alpha(double alpha) const {
  return {r, g, b, static_cast<std::uint8_t>(std::lround(std::clamp(alpha, 0.0, 1.0) * 255.0))};
}

Color Color::mix(Color a, Color b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  const auto m = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround((1.0 - t) * x + t * y));
  };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b), m(a.a, b.a)};
}

const Palette& palette(Theme theme) {
  // Series: Okabe & Ito's colour-blind-safe set (yellow left out: unreadable on white).
  static const Palette light{
      .background = Color::hex(0xFFFFFF),
      .foreground = Color::hex(0x1A1A1A),
      .muted = Color::hex(0x6B6B6B),
      .grid = Color::hex(0xE3E3E3),
      .grain_fill = Color::hex(0xE9E6DF),
      .grain_outline = Color::hex(0x8C8C8C),
      .wall = Color::hex(0x404040),
      .force = Color::hex(0x111111),
      .sliding = Color::hex(0xE0201B),
      .arrow = Color::hex(0x0055C8),
      .strain_set = Color::hex(0xF08C00),
      .panel = Color::hex(0xFFFFFF),
      .series = {Color::hex(0x0072B2), Color::hex(0xD55E00), Color::hex(0x009E73), Color::hex(0xCC79A7),
                 Color::hex(0xE69F00), Color::hex(0x56B4E9), Color::hex(0x000000)},
  };
  static const Palette dark{
      .background = Color::hex(0x15171A),
      .foreground = Color::hex(0xECECEC),
      .muted = Color::hex(0x9A9A9A),
      .grid = Color::hex(0x30343A),
      .grain_fill = Color::hex(0x3A3D42),
      .grain_outline = Color::hex(0x7D828A),
      .wall = Color::hex(0x62676F),
      .force = Color::hex(0xF4F4F4),
      .sliding = Color::hex(0xFF4B3E),
      .arrow = Color::hex(0x5CB8FF),
      .strain_set = Color::hex(0xFFB000),
      .panel = Color::hex(0x15171A),
      .series = {Color::hex(0x56B4E9), Color::hex(0xE69F00), Color::hex(0x009E73), Color::hex(0xCC79A7),
                 Color::hex(0xD55E00), Color::hex(0xF0E442), Color::hex(0xFFFFFF)},
  };
  return theme == Theme::kDark ? dark : light;
}

}  // namespace ratchet::render
