// Frame layers, checked on pixels of small hand-built frames (and one from a tiny World).
#include <catch2/catch.hpp>
#include <cmath>

#include "ratchet/render/colormap.h"
#include "ratchet/render/layers.h"
#include "ratchet/sim/world/world.h"
#include "render/frames.h"
#include "support/scenes.h"
#include "support/world.h"

using namespace ratchet;
using namespace ratchet::render;
using namespace ratchet::testing;

namespace {
Layers none() {
  Layers l;
  l.grains = l.walls = l.forces = l.sliding = l.ratchet = l.strain_set = l.hud = l.scale_bar = l.colour_bar =
      false;
  return l;
}
PixelPos pixel_of(const Canvas& c, const Frame& f, const Layers& l, Vec2 w) {
  return frame_layout(c, f, l).view.to_pixel(w);
}
int ix(double v) {
  return static_cast<int>(std::floor(v));
}
}  // namespace

TEST_CASE("layers: a grain's interior has its fill colour, the background is untouched elsewhere",
          "[render][layers]") {
  Frame f = grains_frame({{0.0, 0.0}, {3.0, 0.0}}, 1.0);
  f.grains[0].coordination = 2, f.grains[1].coordination = 6;
  Layers l = none();
  l.grains = true;
  l.fill = GrainFill::kCoordination;
  l.fill_range = std::pair{0.0, 6.0};
  Canvas c(400, 200);
  const Image img = render_frame(c, f, l);
  const PixelPos p0 = pixel_of(c, f, l, {0.0, 0.0}), p1 = pixel_of(c, f, l, {3.0, 0.0});
  CHECK(near(img.at(ix(p0.x), ix(p0.y)), colormap(Colormap::kViridis, 2.0 / 6.0)));
  CHECK(near(img.at(ix(p1.x), ix(p1.y)), colormap(Colormap::kViridis, 1.0)));
  // Between the grains and far from them: pure background.
  const PixelPos gap = pixel_of(c, f, l, {1.5, 0.0});
  CHECK(img.at(ix(gap.x), ix(gap.y)) == Color(255, 255, 255));
  // Everywhere outside the two grains (less a pixel of anti-aliasing), nothing was drawn.
  const auto outside = [&](int x, int y) {
    for (const Vec2& g : {Vec2(0, 0), Vec2(3, 0)}) {
      const PixelPos lo = pixel_of(c, f, l, g + Vec2(-0.5, 0.5)), hi = pixel_of(c, f, l, g + Vec2(0.5, -0.5));
      if (x >= lo.x - 2 && x <= hi.x + 2 && y >= lo.y - 2 && y <= hi.y + 2) return false;
    }
    return true;
  };
  int touched = 0, untouched = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (outside(x, y)) (img.at(x, y) == Color(255, 255, 255) ? untouched : touched)++;
  CHECK(touched == 0);
  CHECK(untouched > 400 * 200 / 2);
  // The fill covers about the grain's area (1 ℓ²): scale² pixels of each colour.
  const double s = frame_layout(c, f, l).view.to_pixels(1.0);
  const int n = count(img, [&](Color p) { return near(p, colormap(Colormap::kViridis, 1.0)); });
  CHECK(n == Approx(s * s).epsilon(0.15));
  // Without a fill, the theme's grain colour.
  l.fill = GrainFill::kNone;
  const Image plain = render_frame(c, f, l);
  CHECK(near(plain.at(ix(p0.x), ix(p0.y)), palette(Theme::kLight).grain_fill));
}

TEST_CASE("layers: rotation is coloured on a diverging map centred on zero", "[render][layers]") {
  Frame f = grains_frame({{0.0, 0.0}, {2.0, 0.0}, {4.0, 0.0}});
  f.grains[0].rotation = -0.1, f.grains[1].rotation = 0.0, f.grains[2].rotation = 0.1;
  Layers l = none();
  l.grains = true;
  l.fill = GrainFill::kRotation;
  const auto range = fill_range(grain_values(f, l.fill), l.fill, l);
  CHECK(range.first == Approx(-0.1));
  CHECK(range.second == Approx(0.1));
  Canvas c(300, 100);
  const Image img = render_frame(c, f, l);
  const Color neg = img.at(ix(pixel_of(c, f, l, {0, 0}).x), ix(pixel_of(c, f, l, {0, 0}).y));
  const Color mid = img.at(ix(pixel_of(c, f, l, {2, 0}).x), ix(pixel_of(c, f, l, {2, 0}).y));
  const Color pos = img.at(ix(pixel_of(c, f, l, {4, 0}).x), ix(pixel_of(c, f, l, {4, 0}).y));
  CHECK(neg.b > neg.r + 80);            // blue
  CHECK(pos.r > pos.b + 80);            // red
  CHECK(std::abs(mid.r - mid.b) < 10);  // grey
}

TEST_CASE("layers: a force line is as wide as its normal force says", "[render][layers]") {
  // Two pairs of grains, far apart: the top pair's contact carries three times the bottom one's.
  Frame f = grains_frame({{0, 0}, {4, 0}, {0, 4}, {4, 4}}, 0.5);
  f.contacts.push_back(contact(0, 1, {2, 0}, {-1, 0}, 1.0));
  f.contacts.push_back(contact(2, 3, {2, 4}, {-1, 0}, 3.0));
  Layers l = none();
  l.forces = true;
  l.force_width = 0.2;
  Canvas c(300, 300);
  const Image img = render_frame(c, f, l);
  const PixelPos weak = pixel_of(c, f, l, {2, 0}), strong = pixel_of(c, f, l, {2, 4});
  const auto ink = [](Color p) { return p.r < 128; };
  // Ink across each line, in a column through its middle.
  const int w_weak = count(img, ink, ix(weak.x), ix(weak.y) - 40, ix(weak.x) + 1, ix(weak.y) + 40);
  const int w_strong = count(img, ink, ix(strong.x), ix(strong.y) - 40, ix(strong.x) + 1, ix(strong.y) + 40);
  CHECK(w_weak >= 2);
  CHECK(w_strong > 2 * w_weak);
  CHECK(w_strong < 4 * w_weak);
  // The line joins the centroids (through the contact point): ink near both ends too.
  const PixelPos a = pixel_of(c, f, l, {0.3, 0}), b = pixel_of(c, f, l, {3.7, 0});
  CHECK(ink(img.at(ix(a.x), ix(a.y))));
  CHECK(ink(img.at(ix(b.x), ix(b.y))));
  // And a thicker nominal width covers more pixels overall.
  const int total = count(img, ink);
  l.force_width = 0.4;
  CHECK(count(render_frame(c, f, l), ink) > 1.6 * total);
}

TEST_CASE("layers: a fixed force reference keeps a chain's width meaning the same force in every frame",
          "[render][layers]") {
  // Frame B carries twice frame A's forces. Scaled by each frame's own mean they look alike; with
  // one reference for both, B's chains are twice as wide.
  Frame a = grains_frame({{0, 0}, {4, 0}, {0, 4}, {4, 4}}, 0.5);
  a.contacts.push_back(contact(0, 1, {2, 0}, {-1, 0}, 1.0));
  a.contacts.push_back(contact(2, 3, {2, 4}, {-1, 0}, 3.0));
  Frame b = a;
  for (FrameContact& k : b.contacts) k.fn *= 2.0;
  Layers l = none();
  l.forces = true;
  l.force_width = 0.1;
  Canvas c(300, 300);
  const auto ink = [](Color p) { return p.r < 128; };
  const PixelPos weak = pixel_of(c, a, l, {2, 0});
  const auto width_at = [&](const Image& img) {
    return count(img, ink, ix(weak.x), ix(weak.y) - 40, ix(weak.x) + 1, ix(weak.y) + 40);
  };
  CHECK(width_at(render_frame(c, a, l)) == width_at(render_frame(c, b, l)));
  l.force_reference = mean_normal_force(b);  // 4: B's mean, drawn force_width wide
  CHECK(mean_normal_force(a) == 2.0);
  const int wa = width_at(render_frame(c, a, l)), wb = width_at(render_frame(c, b, l));
  CHECK(wa >= 2);
  CHECK(wb >= 2 * wa - 1);
  CHECK(wb <= 2 * wa + 1);
}

TEST_CASE("layers: on filled grains a force line has a casing of the background colour", "[render][layers]") {
  // Dark theme, grains filled by rotation 0: the cool-warm map's light grey middle, near the dark
  // theme's light force colour. Beside the line, the casing is the background's dark colour.
  Frame f = grains_frame({{0, 0}, {1.0, 0}}, 1.0);
  f.contacts.push_back(contact(0, 1, {0.5, 0}, {-1, 0}, 1.0));
  Layers l = none();
  l.grains = l.forces = true;
  l.fill = GrainFill::kRotation;
  l.fill_range = std::pair{-0.1, 0.1};
  l.force_width = 0.1;
  Canvas c(400, 300, Theme::kDark);
  const Palette& pal = palette(Theme::kDark);
  const Image img = render_frame(c, f, l);
  const FrameLayout lay = frame_layout(c, f, l);
  const PixelPos mid = lay.view.to_pixel(Vec2(0.25, 0.0));
  const double half = 0.5 * 0.1 * lay.view.to_pixels(1.0);
  CHECK(near(img.at(ix(mid.x), ix(mid.y)), pal.force, 40));  // the line
  const Color beside = img.at(ix(mid.x), ix(mid.y - half - 1.5));
  CHECK(near(beside, pal.background, 40));  // its casing, not the light fill
  const Color fill = img.at(ix(mid.x), ix(mid.y - half - 12));
  CHECK(fill.r > 150);  // the light fill further out
  // Unfilled grains: no casing (the line sits on the plain grain colour).
  l.fill = GrainFill::kNone;
  CHECK(near(render_frame(c, f, l).at(ix(mid.x), ix(mid.y - half - 1.5)), pal.grain_fill, 12));
  CHECK_FALSE(near(pal.grain_fill, pal.background, 12));
}

TEST_CASE("layers: a ratchet arrow points along +u (more ink on its head side), none for NaN",
          "[render][layers]") {
  Frame f = grains_frame({{-1, 0}, {1, 0}}, 0.5);
  f.contacts.push_back(contact(0, 1, {0, 0}, {-1, 0}, 1.0));  // t = ẑ × n = (0, −1)
  f.contacts[0].dxi_cycle = 6e-4;                             // u = 500 · 6e-4 · t = (0, −0.3)
  Layers l = none();
  l.ratchet = true;
  Canvas c(200, 400);
  const Color arrow = palette(Theme::kLight).arrow;
  const auto blue = [&](Color p) { return near(p, arrow, 60); };
  struct Ink {
    double coverage = 0;  // Σ alpha of the arrow colour over white (from the red channel: 0 in the arrow)
    int widest = 0;       // the most arrow-coloured pixels in one row
  };
  // Ink on the two sides of the arrow's middle (screen rows, y down).
  const auto halves = [&](const Frame& fr) {
    const Image img = render_frame(c, fr, l);
    const PixelPos p = pixel_of(c, fr, l, {0, 0});
    const PixelPos tip =
        pixel_of(c, fr, l, Vec2(0, 0) + 500 * fr.contacts[0].dxi_cycle * fr.contacts[0].tangent());
    const double mid = 0.5 * (p.y + tip.y);
    Ink below, above;
    for (int y = 0; y < img.height; ++y) {
      Ink& h = y + 0.5 > mid ? below : above;
      h.widest = std::max(h.widest, count(img, blue, 0, y, img.width, y + 1));
      for (int x = 0; x < img.width; ++x) h.coverage += (255 - img.at(x, y).r) / 255.0;
    }
    return std::pair{below, above};
  };
  const auto [head, tail] = halves(f);  // the tip is below the contact point on screen
  CHECK(tail.coverage > 10);
  CHECK(head.coverage > 1.25 * tail.coverage);
  CHECK(head.widest >= 2 * tail.widest);
  f.contacts[0].dxi_cycle = -6e-4;  // reversed: it points up
  const auto [below, above] = halves(f);
  CHECK(above.coverage > 1.25 * below.coverage);
  CHECK(above.widest >= 2 * below.widest);
  f.contacts[0].dxi_cycle = std::numeric_limits<double>::quiet_NaN();
  CHECK(count(render_frame(c, f, l), blue) == 0);
}

TEST_CASE("layers: a sliding marker covers no other contact's point", "[render][layers]") {
  // A sliding contact with a non-sliding one 0.06 l away (the marker's full radius is 0.11 l): the
  // non-sliding point keeps no red, and a far sliding contact keeps its full-size marker.
  Frame f = grains_frame({{0, 0}, {1, 0}, {5, 0}, {6, 0}}, 0.9);
  f.contacts.push_back(contact(0, 1, {0.5, 0.0}, {-1, 0}, 1.0));
  f.contacts.push_back(contact(0, 1, {0.5, 0.06}, {-1, 0}, 1.0));
  f.contacts.push_back(contact(2, 3, {5.5, 0.0}, {-1, 0}, 1.0));
  f.contacts[0].sliding = true, f.contacts[2].sliding = true;
  Layers l = none();
  l.sliding = true;
  Canvas c(800, 300);
  const Palette& pal = palette(Theme::kLight);
  const Image img = render_frame(c, f, l);
  const auto red_near = [&](Vec2 w, int half) {
    const PixelPos q = pixel_of(c, f, l, w);
    return count(
        img, [&](Color k) { return near(k, pal.sliding, 30); }, ix(q.x) - half, ix(q.y) - half,
        ix(q.x) + half + 1, ix(q.y) + half + 1);
  };
  CHECK(red_near({0.5, 0.0}, 0) == 1);   // the sliding contact is marked
  CHECK(red_near({0.5, 0.06}, 0) == 0);  // its non-sliding neighbour is not covered
  // The lone sliding contact's marker is full size: red 0.08 l from its centre.
  CHECK(red_near({5.5, 0.08}, 0) == 1);
  CHECK(red_near({0.5, -0.08}, 0) == 0);  // the crowded one was made smaller
}

TEST_CASE("layers: sliding contacts, walls and the strain set are drawn only when on", "[render][layers]") {
  Frame f = grains_frame({{0, 0}, {1, 0}, {3, 0}}, 1.0);
  f.contacts.push_back(contact(0, 1, {0.5, 0}, {-1, 0}, 1.0));
  f.contacts[0].sliding = true;
  f.walls[0] = -0.5;  // bottom
  f.strain_set = {2};
  const Palette& pal = palette(Theme::kLight);
  Canvas c(400, 200);
  const auto has = [&](const Image& img, Color col) {
    return count(img, [&](Color p) { return near(p, col, 8); });
  };
  Layers l = none();
  l.grains = true;
  const Image bare = render_frame(c, f, l);
  CHECK(has(bare, pal.sliding) == 0);
  CHECK(has(bare, pal.wall) == 0);
  CHECK(has(bare, pal.strain_set) == 0);
  l.sliding = l.walls = l.strain_set = true;
  const Image all = render_frame(c, f, l);
  const PixelPos k = pixel_of(c, f, l, {0.5, 0});
  CHECK(near(all.at(ix(k.x), ix(k.y)), pal.sliding, 8));
  const PixelPos w = pixel_of(c, f, l, {1.0, -0.65});  // inside the wall band below y = −0.5
  CHECK(near(all.at(ix(w.x), ix(w.y)), pal.wall, 8));
  // The strain-set outline runs along grain 2's edge, not grain 0's.
  const PixelPos e2 = pixel_of(c, f, l, {3.5, 0}), e0 = pixel_of(c, f, l, {-0.5, 0});
  CHECK(has(all, pal.strain_set) > 20);
  CHECK(count(
            all, [&](Color p) { return near(p, pal.strain_set, 40); }, ix(e2.x) - 3, ix(e2.y) - 3,
            ix(e2.x) + 3, ix(e2.y) + 3) > 0);
  CHECK(count(
            all, [&](Color p) { return near(p, pal.strain_set, 40); }, ix(e0.x) - 3, ix(e0.y) - 3,
            ix(e0.x) + 3, ix(e0.y) + 3) == 0);
}

TEST_CASE("layers: the panel shows only what the frame knows, the world area stays clear of it",
          "[render][layers]") {
  Frame f = grains_frame({{0, 0}, {2, 0}});
  Layers l = none();
  l.hud = true;
  Canvas c(800, 400);
  const FrameLayout lay = frame_layout(c, f, l);
  CHECK(lay.panel.x0 >= lay.world.x1);
  const auto ink = [](Color p) { return p.r < 160; };
  const auto panel_ink = [&](const Image& img) {
    return count(img, ink, ix(lay.panel.x0), ix(lay.panel.y0), ix(lay.panel.x1), ix(lay.panel.y1));
  };
  const int unknown = panel_ink(render_frame(c, f, l));  // only the step line and the counts
  CHECK(unknown > 0);
  f.hud.stage = "cycling", f.hud.cycle = 12, f.hud.t_over_t0 = 1.25, f.hud.sigma1_over_p0 = 1.1,
  f.hud.gamma = 2e-4;
  f.hud.phi = 0.84;
  const int known = panel_ink(render_frame(c, f, l));
  CHECK(known > 2 * unknown);
  l.hud = false;  // no panel layer at all: the world takes the whole width, nothing is drawn
  CHECK(frame_layout(c, f, l).world.x1 > lay.world.x1);
  CHECK(count(render_frame(c, f, l), ink) == 0);
}

TEST_CASE("layers: a frictionless frame's panel neither keys nor counts sliding contacts",
          "[render][layers]") {
  // The key's sliding sample is a disc of the sliding colour in the panel; without friction no
  // contact can slide, so the sample and the count's ", 0 sliding" go (less ink in the panel).
  Frame f = grains_frame({{0, 0}, {1, 0}}, 1.0);
  f.contacts.push_back(contact(0, 1, {0.5, 0}, {-1, 0}, 1.0));
  Layers l = none();
  l.hud = l.sliding = true;
  Canvas c(800, 400);
  const FrameLayout lay = frame_layout(c, f, l);
  const Palette& pal = palette(Theme::kLight);
  const auto in_panel = [&](const Image& img, auto&& pick) {
    return count(img, pick, ix(lay.panel.x0), ix(lay.panel.y0), ix(lay.panel.x1), ix(lay.panel.y1));
  };
  const auto red = [&](Color p) { return near(p, pal.sliding, 30); };
  const auto ink = [](Color p) { return p.r < 160; };
  const Image with = render_frame(c, f, l);
  f.friction = false;
  const Image without = render_frame(c, f, l);
  CHECK(in_panel(with, red) > 10);
  CHECK(in_panel(without, red) == 0);
  CHECK(in_panel(without, ink) < in_panel(with, ink));
}

TEST_CASE("layers: the colour bar runs from the low colour at the bottom to the high one at the top",
          "[render][layers]") {
  Frame f = grains_frame({{0, 0}, {2, 0}});
  f.grains[0].mean_stress = 0.0, f.grains[1].mean_stress = 2e-3;
  Layers l = none();
  l.grains = true, l.colour_bar = true, l.fill = GrainFill::kMeanStress;
  Canvas c(800, 400);
  const Image img = render_frame(c, f, l);
  const FrameLayout lay = frame_layout(c, f, l);
  const Color low = colormap(Colormap::kViridis, 0.0), high = colormap(Colormap::kViridis, 1.0);
  // Search the panel's left column band for the bar's extreme colours.
  int y_low = -1, y_high = -1;
  for (int y = ix(lay.panel.y0); y < ix(lay.panel.y1); ++y) {
    const Color p = img.at(ix(lay.panel.x0) + 6, y);
    if (near(p, low, 12)) y_low = y;
    if (y_high < 0 && near(p, high, 12)) y_high = y;
  }
  REQUIRE(y_low > 0);
  REQUIRE(y_high > 0);
  CHECK(y_high < y_low);
}

TEST_CASE("layers: the same frame renders to the same pixels, on this or another canvas",
          "[render][layers]") {
  Frame f = grains_frame({{0, 0}, {1, 0}, {0.5, 1}});
  f.contacts.push_back(contact(0, 1, {0.5, 0}, {-1, 0}, 2.0));
  f.contacts.push_back(contact(0, 2, {0.25, 0.5}, {-1, -1}, 1.0));
  f.contacts[1].sliding = true, f.contacts[1].dxi_cycle = 1e-3;
  f.walls = {-0.6, 1.6, -0.6, 1.6};
  f.hud.cycle = 3;
  Canvas a(320, 240), b(320, 240);
  const Image first = render_frame(a, f, Layers::all());
  CHECK(render_frame(a, f, Layers::all()).rgba == first.rgba);
  CHECK(render_frame(b, f, Layers::all()).rgba == first.rgba);
}

TEST_CASE("layers: a Frame made from a World draws its force network", "[render][layers]") {
  World w = make_world(voronoi_box(6, 6, 2));
  REQUIRE(w.advance(3000));
  REQUIRE(w.contact_count() > 10);
  const Frame f = make_frame(w);
  Layers l = none();
  l.forces = true;
  Canvas c(300, 300);
  const Image img = render_frame(c, f, l);
  const int ink = count(img, [](Color p) { return p.r < 128; });
  CHECK(ink > 300);
  // Every grain centroid with a contact lies on ink (the chains meet at the centroids).
  const FrameLayout lay = frame_layout(c, f, l);
  int on_ink = 0, with_contacts = 0;
  for (const FrameGrain& g : f.grains) {
    if (g.coordination == 0) continue;
    ++with_contacts;
    const PixelPos p = lay.view.to_pixel(g.position);
    on_ink +=
        count(
            img, [](Color q) { return q.r < 200; }, ix(p.x) - 1, ix(p.y) - 1, ix(p.x) + 2, ix(p.y) + 2) > 0;
  }
  // (a grain whose contacts are all far below the mean force may have only faint ink)
  CHECK(on_ink >= 0.9 * with_contacts);
  CHECK(with_contacts > 20);
}

TEST_CASE("layers: a fixed view keeps a moving grain's size, where each frame's own bounds zoom",
          "[render][layers]") {
  // Two frames of one unit square, the second after it moved 3 ℓ: fitted to each frame alone the
  // square fills the view in both (same pixel size, but the motion is lost); with one view for the
  // two (ratchet render's union of the frames' bounds) it keeps its size and is seen to move.
  Canvas c(800, 600);
  const Frame a = grains_frame({Vec2(0.0, 0.0)}), b = grains_frame({Vec2(3.0, 0.0)});
  Layers own = none();
  own.grains = true;
  CHECK(pixel_of(c, a, own, Vec2(0.0, 0.0)).x == Approx(pixel_of(c, b, own, Vec2(3.0, 0.0)).x));
  Layers fixed = own;
  fixed.view_bounds = std::array<double, 4>{-0.5, -0.5, 3.5, 0.5};
  const double side_a = pixel_of(c, a, fixed, Vec2(0.5, 0.0)).x - pixel_of(c, a, fixed, Vec2(-0.5, 0.0)).x;
  const double side_b = pixel_of(c, b, fixed, Vec2(3.5, 0.0)).x - pixel_of(c, b, fixed, Vec2(2.5, 0.0)).x;
  CHECK(side_a == Approx(side_b));
  CHECK(pixel_of(c, b, fixed, Vec2(3.0, 0.0)).x - pixel_of(c, a, fixed, Vec2(0.0, 0.0)).x ==
        Approx(3.0 * side_a));
}

TEST_CASE("layers: a view held at least at a box stays fixed inside it and widens for what leaves it",
          "[render][layers]") {
  // A run writing its frames holds the scene's starting box: a square moving inside the box keeps
  // its pixel size and is seen to move; a square beyond the box widens the view to hold it.
  Canvas c(800, 600);
  Layers l = none();
  l.grains = true;
  l.view_at_least = std::array<double, 4>{-0.5, -0.5, 5.5, 0.5};
  const Frame a = grains_frame({Vec2(0.0, 0.0)}), b = grains_frame({Vec2(3.0, 0.0)});
  const auto side = [&](const Frame& f, double x) {
    return pixel_of(c, f, l, Vec2(x + 0.5, 0.0)).x - pixel_of(c, f, l, Vec2(x - 0.5, 0.0)).x;
  };
  CHECK(side(a, 0.0) == Approx(side(b, 3.0)));
  CHECK(pixel_of(c, b, l, Vec2(3.0, 0.0)).x - pixel_of(c, a, l, Vec2(0.0, 0.0)).x ==
        Approx(3.0 * side(a, 0.0)));
  // Beyond the box: the view holds the box and the square (it reaches x = 10.5), so the square is smaller.
  const Frame far = grains_frame({Vec2(10.0, 0.0)});
  CHECK(side(far, 10.0) == Approx(side(a, 0.0) * 6.0 / 11.0).epsilon(0.02));
  const FrameLayout lay = frame_layout(c, far, l);
  CHECK(lay.view.to_pixel(Vec2(10.5, 0.0)).x <= lay.world.x1 + 1.0);
  CHECK(lay.view.to_pixel(Vec2(-0.5, 0.0)).x >= lay.world.x0 - 1.0);
  // A fixed view_bounds takes precedence: fitted to the square alone, it is drawn larger.
  const double held = side(a, 0.0);
  l.view_bounds = std::array<double, 4>{-0.5, -0.5, 0.5, 0.5};
  CHECK(side(a, 0.0) > 2.0 * held);
}
