// The canvas: no display, sizes, themes, fills in either orientation, text, the View transform.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <string>

#include "ratchet/render/canvas.h"
#include "render/frames.h"

using namespace ratchet;
using namespace ratchet::render;
using namespace ratchet::testing;

TEST_CASE("canvas: renders with no display (DISPLAY unset)", "[render][canvas]") {
  ::unsetenv("DISPLAY");
  REQUIRE(std::getenv("DISPLAY") == nullptr);
  Canvas c(64, 48);
  c.begin();
  c.fill_rect({8, 8, 24, 24}, Color(10, 200, 30));
  const Image img = c.end();
  REQUIRE(img.width == 64);
  REQUIRE(img.height == 48);
  CHECK(img.at(16, 16) == Color(10, 200, 30));
  CHECK(img.at(40, 40) == Color(255, 255, 255));
  CHECK(img.at(0, 0) == Color(255, 255, 255));
  CHECK(c.last_frame_stats().triangles == 2);  // one rectangle: two triangles, no fringe
}

TEST_CASE("canvas: rows come back top first (y down)", "[render][canvas]") {
  Canvas c(32, 32);
  c.begin();
  c.fill_rect({0, 0, 32, 4}, Color(255, 0, 0));  // a red band along the top
  const Image img = c.end();
  CHECK(img.at(10, 1) == Color(255, 0, 0));
  CHECK(img.at(10, 30) == Color(255, 255, 255));
}

TEST_CASE("canvas: any size up to 8192 px works, 8193 and 0 are refused with one line", "[render][canvas]") {
  {
    Canvas wide(8192, 8);
    wide.begin();
    wide.fill_rect({8180, 0, 8192, 8}, Color(0, 0, 255));
    const Image img = wide.end();
    CHECK(img.at(8191, 4) == Color(0, 0, 255));
    CHECK(img.at(0, 4) == Color(255, 255, 255));
  }
  {
    Canvas big(8192, 8192);
    big.begin();
    big.fill_rect({8100, 8100, 8192, 8192}, Color(0, 0, 255));
    const Image img = big.end();
    REQUIRE(img.rgba.size() == std::size_t{8192} * 8192 * 4);
    CHECK(img.at(8191, 8191) == Color(0, 0, 255));
    CHECK(img.at(4000, 4000) == Color(255, 255, 255));
  }
  for (auto [w, h] : {std::pair{8193, 100}, std::pair{100, 8193}, std::pair{0, 10}, std::pair{10, -1}}) {
    try {
      Canvas bad(w, h);
      FAIL("a " << w << " x " << h << " canvas was accepted");
    } catch (const RenderError& e) {
      const std::string what = e.what();
      CHECK(what.find("out of range") != std::string::npos);
      CHECK(what.find("8192") != std::string::npos);
      CHECK(what.find('\n') == std::string::npos);
    }
  }
  Canvas c(16, 16);
  CHECK_THROWS_AS(c.resize(8193, 16), RenderError);
  c.resize(40, 20);
  c.begin();
  const Image img = c.end();
  CHECK(img.width == 40);
  CHECK(img.height == 20);
}

TEST_CASE("canvas: themes give their background", "[render][canvas]") {
  Canvas c(16, 16, Theme::kDark);
  c.begin();
  Image img = c.end();
  CHECK(img.at(8, 8) == palette(Theme::kDark).background);
  CHECK(palette(Theme::kDark).background != palette(Theme::kLight).background);
  c.set_theme(Theme::kLight);
  c.begin();
  img = c.end();
  CHECK(img.at(8, 8) == Color(255, 255, 255));
}

TEST_CASE("canvas: convex fills work in either orientation, anti-aliased at the edge", "[render][canvas]") {
  Canvas c(100, 50);
  const PixelPos cw[4] = {{10, 10}, {40, 10}, {40, 40}, {10, 40}};   // clockwise on screen
  const PixelPos ccw[4] = {{60, 10}, {60, 40}, {90, 40}, {90, 10}};  // counter-clockwise
  const Color col(200, 40, 40);
  c.begin();
  c.fill_convex(cw, col);
  c.fill_convex(ccw, col);
  const PixelPos tri[3] = {{5, 48}, {95, 44}, {95, 48}};  // a sliver: edge pixels are blends
  c.fill_convex(tri, Color(0, 0, 0));
  const Image img = c.end();
  CHECK(img.at(25, 25) == col);
  CHECK(img.at(75, 25) == col);
  // Both squares cover the same number of pixels of their colour: neither lost its fringe inward.
  const auto is_col = [&](Color p) { return near(p, col, 0); };
  CHECK(count(img, is_col, 0, 0, 50, 43) == count(img, is_col, 50, 0, 100, 43));
  CHECK(count(img, is_col, 0, 0, 50, 43) >= 29 * 29);
  // Anti-aliasing: some pixels of the sliver are neither white nor black.
  const int grey = count(
      img, [](Color p) { return p.r > 20 && p.r < 235; }, 0, 43, 100, 50);
  CHECK(grey > 10);
}

TEST_CASE("canvas: text is drawn in DejaVu Sans, measured, and turned", "[render][canvas]") {
  Canvas c(400, 300);
  CHECK(c.has_truetype_font());  // fonts-dejavu-core is a dependency of the build
  const PixelPos small = c.text_size("Force chains 0.25", 14);
  const PixelPos large = c.text_size("Force chains 0.25", 28);
  CHECK(small.x > 50);
  CHECK(large.x == Approx(2 * small.x).epsilon(0.1));
  CHECK(large.y == Approx(28).margin(2));
  const auto ink = [](Color p) { return p.r < 128; };
  c.begin();
  c.text({10, 10}, "σ₁/p₀ = 1.25, γ, Φ, ℓ", Color(0, 0, 0), 24);
  c.text({300, 150}, "upwards", Color(0, 0, 0), 24, Align::kCenter, Align::kCenter, 1.5707963267948966);
  const Image img = c.end();
  CHECK(count(img, ink, 0, 0, 400, 50) > 150);
  // The turned text stands in a tall, narrow box around its anchor.
  int xmin = 400, xmax = 0, ymin = 300, ymax = 0;
  for (int y = 60; y < 300; ++y)
    for (int x = 200; x < 400; ++x)
      if (ink(img.at(x, y)))
        xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y),
        ymax = std::max(ymax, y);
  REQUIRE(xmax > xmin);
  CHECK(ymax - ymin > 3 * (xmax - xmin));
  CHECK(std::abs(0.5 * (ymin + ymax) - 150) < 4);
}

TEST_CASE("canvas: a frame is one at a time on a thread, and drawing needs a frame", "[render][canvas]") {
  Canvas a(8, 8), b(8, 8);
  CHECK_THROWS_AS(a.line({0, 0}, {1, 1}, Color(), 1.0), std::logic_error);
  a.begin();
  CHECK(a.in_frame());
  CHECK_THROWS_AS(b.begin(), std::logic_error);
  a.end();
  b.begin();  // now it can
  b.end();
  CHECK_THROWS_AS(a.end(), std::logic_error);
}

TEST_CASE("canvas: another canvas can be made and dropped while a frame is open", "[render][canvas]") {
  Canvas outer(32, 32);
  outer.begin();
  outer.fill_rect({0, 0, 16, 32}, Color(0, 128, 0));
  {
    Canvas inner(8, 8, Theme::kDark);  // must not deadlock, nor steal the open frame's contexts
    CHECK(inner.width() == 8);
  }
  const Image img = outer.end();
  CHECK(img.at(4, 4) == Color(0, 128, 0));
  CHECK(img.at(28, 4) == Color(255, 255, 255));
  Canvas later(8, 8);  // and the lock was given back
  later.begin();
  CHECK(later.end().at(2, 2) == Color(255, 255, 255));
}

TEST_CASE("view: fit keeps the aspect, centres the box and flips y", "[render][view]") {
  const PixelRect area{0, 0, 200, 100};
  const View v = View::fit(0, 0, 10, 10, area, 10);  // a square world in a wide area
  CHECK(v.scale_x() == Approx(8.0));                 // (100 − 2·10) / 10
  CHECK(v.scale_y() == Approx(8.0));
  const PixelPos lo = v.to_pixel(0, 0), hi = v.to_pixel(10, 10);
  CHECK(lo.y == Approx(90));  // world bottom at the bottom of the area, less the margin
  CHECK(hi.y == Approx(10));
  CHECK(0.5 * (lo.x + hi.x) == Approx(100));  // centred horizontally
  const Vec2 back = v.to_world(v.to_pixel(3.5, 7.25));
  CHECK(back.x() == Approx(3.5));
  CHECK(back.y() == Approx(7.25));
  const View s = View::stretch(0, -1, 4, 1, {10, 20, 110, 70});
  CHECK(s.to_pixel(0, -1).x == Approx(10));
  CHECK(s.to_pixel(0, -1).y == Approx(70));
  CHECK(s.to_pixel(4, 1).x == Approx(110));
  CHECK(s.to_pixel(4, 1).y == Approx(20));
}
