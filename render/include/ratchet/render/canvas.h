// render::Canvas: an off-screen RGBA image drawn with Dear ImGui draw lists, rasterised by OpenGL 3
// on OSMesa (Mesa's llvmpipe, no X server, no DISPLAY), and read back into memory.
//
// [SECTION] index
//   RenderError  what every failure of the renderer throws: one line
//   Color        8-bit sRGB colour with alpha
//   Theme        light (white background) or dark, and the colours of each
//   PixelPos     a point in pixels: origin at the top-left corner, y down
//   PixelRect    an axis-aligned pixel rectangle
//   View         world (ℓ, y up) → pixels (y down): the one place where y flips
//   Image        RGBA pixels read back from a canvas, top row first
//   Canvas       the context, the primitives, begin()/end()
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "ratchet/sim/core/math.h"

namespace ratchet::render {

/// A renderer failure (size out of range, OSMesa/OpenGL failure, a file that cannot be written).
/// The message is one line.
struct RenderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// An 8-bit sRGB colour, straight (not premultiplied) alpha.
struct Color {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;

  constexpr Color() = default;
  constexpr Color(std::uint8_t r_, std::uint8_t g_, std::uint8_t b_, std::uint8_t a_ = 255)
      : r(r_), g(g_), b(b_), a(a_) {}
  /// From 0xRRGGBB.
  static constexpr Color hex(std::uint32_t rgb) {
    return {static_cast<std::uint8_t>(rgb >> 16), static_cast<std::uint8_t>(rgb >> 8),
            static_cast<std::uint8_t>(rgb)};
  }
  /// The same colour with alpha = `alpha` (0..1).
  Color with_alpha(double alpha) const;
  /// (1 − t) a + t b, channel by channel (t in 0..1).
  static Color mix(Color a, Color b, double t);
  friend constexpr bool operator==(Color, Color) = default;
};

enum class Theme { kLight, kDark };

/// The colours of a theme: what each layer and plot element is drawn with.
struct Palette {
  Color background, foreground, muted, grid;
  Color grain_fill, grain_outline, wall, force, sliding, arrow, strain_set, panel;
  std::vector<Color> series;  ///< plot series colours, in order (Okabe–Ito, colour-blind safe)
};
const Palette& palette(Theme theme);

/// A point in pixels: (0, 0) is the top-left corner of the top-left pixel, x right, y down; the
/// centre of pixel (i, j) is (i + 0.5, j + 0.5).
struct PixelPos {
  double x = 0.0, y = 0.0;
};

struct PixelRect {
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;  ///< top-left (x0, y0), bottom-right (x1, y1)
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
  bool contains(PixelPos p) const { return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1; }
  /// This rectangle shrunk by `d` pixels on every side.
  PixelRect inset(double d) const { return {x0 + d, y0 + d, x1 - d, y1 - d}; }
};

/// Maps world coordinates (unit: ℓ, y up) to pixels (y down). Every world→screen transform in the
/// renderer goes through a View, so the y flip (which also turns counter-clockwise world polygons
/// into the clockwise screen polygons ImGui fills) lives here only.
class View {
 public:
  View() = default;
  /// The world box [xmin, xmax] × [ymin, ymax] fitted into `area` at one scale for both axes
  /// (shapes keep their aspect), centred, `margin` pixels inside `area` on every side.
  static View fit(double xmin, double ymin, double xmax, double ymax, const PixelRect& area,
                  double margin = 0.0);
  /// The box stretched onto `area` with independent x and y scales (plots: the axes box).
  static View stretch(double xmin, double ymin, double xmax, double ymax, const PixelRect& area);

  PixelPos to_pixel(double x, double y) const { return {ox_ + sx_ * x, oy_ - sy_ * y}; }
  PixelPos to_pixel(const Vec2& w) const { return to_pixel(w.x(), w.y()); }
  Vec2 to_world(PixelPos p) const { return Vec2((p.x - ox_) / sx_, (oy_ - p.y) / sy_); }
  /// A world length along x in pixels (for fit(), the scale of both axes; unit: px/ℓ).
  double to_pixels(double length) const { return sx_ * length; }
  double scale_x() const { return sx_; }
  double scale_y() const { return sy_; }

 private:
  double sx_ = 1.0, sy_ = 1.0;  // pixels per world unit
  double ox_ = 0.0, oy_ = 0.0;  // pixel position of the world origin
};

/// RGBA pixels, 4 bytes each, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;

  Color at(int x, int y) const {
    const std::uint8_t* p =
        &rgba[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
              4];
    return {p[0], p[1], p[2], p[3]};
  }
};

enum class Align { kStart, kCenter, kEnd };

/// An off-screen drawing surface. Drawing happens between begin() and end(), in pixel coordinates
/// (PixelPos); lines and fills are anti-aliased. Text is DejaVu Sans when
/// /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf exists (ImGui's built-in bitmap font otherwise).
///
/// Threads: a Canvas is used by one thread at a time and needs no display. Dear ImGui keeps its
/// current context in a process-wide global, so a frame (begin() … end()) holds a process-wide
/// lock: canvases on different threads are safe, their frames take turns.
class Canvas {
 public:
  static constexpr int kMaxSide = 8192;  ///< largest width or height (unit: px)

  /// Throws RenderError if a side is outside 1..kMaxSide or the OpenGL context cannot be created.
  Canvas(int width, int height, Theme theme = Theme::kLight);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const;
  int height() const;
  PixelRect bounds() const { return {0.0, 0.0, static_cast<double>(width()), static_cast<double>(height())}; }
  Theme theme() const;
  const Palette& colors() const { return palette(theme()); }
  void set_theme(Theme theme);
  /// New size (not during a frame). Throws RenderError like the constructor.
  void resize(int width, int height);
  /// True when DejaVu Sans was loaded, false when text falls back to ImGui's built-in font.
  bool has_truetype_font() const;

  /// Starts a frame on a clear background (the theme's). Throws std::logic_error if a frame is
  /// already open on this thread (on this or another canvas).
  void begin();
  /// Rasterises the frame and returns its pixels.
  Image end();
  /// The same, into `out` (its buffer is reused).
  void end(Image& out);
  bool in_frame() const;
  /// Interactive use (`ratchet serve`): the pointer as Dear ImGui should see it in the next frame,
  /// applied by the next begin(). A canvas that is never given one sees no pointer.
  struct Pointer {
    PixelPos pos{-1e30, -1e30};  ///< in this canvas's pixels; far outside = no pointer here
    bool down = false;           ///< the primary button
    double wheel = 0.0;          ///< wheel steps in this frame (+ = away from the user)
    double dt = 1.0 / 60.0;      ///< time since the previous frame (unit: s), > 0
  };
  void set_pointer(const Pointer& pointer);
  /// What the last frame sent to OpenGL: anti-aliased shapes are triangles plus their fringes.
  struct FrameStats {
    int vertices = 0, triangles = 0;
  };
  FrameStats last_frame_stats() const;

  // [SECTION] primitives (between begin() and end(); sizes in pixels). Line widths of 1 px or
  // more are rounded to whole pixels (ImGui's textured lines: a third of the triangles).
  void line(PixelPos a, PixelPos b, Color c, double width = 1.0);
  void polyline(std::span<const PixelPos> points, Color c, double width = 1.0, bool closed = false);
  /// A filled convex polygon, in either orientation (it is turned clockwise on screen here).
  void fill_convex(std::span<const PixelPos> points, Color c);
  void fill_triangle(PixelPos a, PixelPos b, PixelPos c, Color col);
  void fill_rect(const PixelRect& r, Color c);
  /// A vertical colour gradient: `top` at y0 to `bottom` at y1.
  void fill_rect_gradient(const PixelRect& r, Color top, Color bottom);
  void rect(const PixelRect& r, Color c, double width = 1.0);
  void fill_circle(PixelPos centre, double radius, Color c);
  void circle(PixelPos centre, double radius, Color c, double width = 1.0);
  /// UTF-8 text of height `size` px, anchored at `at` by the alignments; `angle` turns it
  /// counter-clockwise on screen about the anchor (π/2: reading upwards, for a y-axis label);
  /// turned text is not clipped.
  void text(PixelPos at, std::string_view utf8, Color c, double size, Align h = Align::kStart,
            Align v = Align::kStart, double angle = 0.0);
  /// Width and height of the text (unit: px); may be called outside a frame.
  PixelPos text_size(std::string_view utf8, double size) const;
  /// Drawing is clipped to `r` until the matching pop_clip().
  void push_clip(const PixelRect& r);
  void pop_clip();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ratchet::render
