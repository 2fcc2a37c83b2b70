// PNG output: decodes back to the same pixels, same input → same bytes, atomic writes.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "ratchet/render/layers.h"
#include "ratchet/render/png.h"
#include "render/frames.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include <stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

using namespace ratchet;
using namespace ratchet::render;
using namespace ratchet::testing;

namespace {
Image gradient(int w, int h, bool alpha) {
  Image img{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &img.rgba[(static_cast<std::size_t>(y) * w + x) * 4];
      p[0] = static_cast<std::uint8_t>(x * 7), p[1] = static_cast<std::uint8_t>(y * 3),
      p[2] = static_cast<std::uint8_t>(x ^ y);
      p[3] = alpha ? static_cast<std::uint8_t>(x + y) : 255;
    }
  return img;
}
std::vector<std::uint8_t> slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("png: decodes to the same pixels, opaque images are stored as RGB", "[render][png]") {
  for (bool alpha : {false, true}) {
    const Image img = gradient(67, 41, alpha);
    for (int level : {1, 6, 9}) {
      const std::vector<std::uint8_t> png = encode_png(img, {.level = level});
      REQUIRE(png.size() > 33);
      CHECK(png[0] == 0x89);
      CHECK(png[1] == 'P');
      CHECK(png[25] == (alpha ? 6 : 2));  // IHDR colour type: RGBA or RGB
      int w = 0, h = 0, n = 0;
      stbi_uc* back = stbi_load_from_memory(png.data(), static_cast<int>(png.size()), &w, &h, &n, 4);
      REQUIRE(back != nullptr);
      CHECK(w == 67);
      CHECK(h == 41);
      CHECK(std::equal(img.rgba.begin(), img.rgba.end(), back));
      stbi_image_free(back);
    }
  }
}

TEST_CASE("png: the same rendered frame gives byte-identical files", "[render][png]") {
  Frame f = grains_frame({{0, 0}, {1, 0}, {2, 0.2}});
  f.contacts.push_back(contact(0, 1, {0.5, 0}, {-1, 0}, 1.0));
  f.hud.stage = "cycling", f.hud.cycle = 7, f.hud.phi = 0.83;
  const ScratchDir tmp("png_same");
  const std::filesystem::path a = tmp / "a.png", b = tmp / "b.png";
  {
    Canvas c(640, 480);
    write_png(a, render_frame(c, f, Layers::all()));
  }
  {
    Canvas c(640, 480);
    render_frame(c, f, Layers::all(GrainFill::kRotation));  // something else first
    write_png(b, render_frame(c, f, Layers::all()));
  }
  const auto ba = slurp(a), bb = slurp(b);
  REQUIRE(ba.size() > 1000);
  CHECK(ba == bb);
  // A different frame does give different bytes.
  f.grains[2].position.x() += 0.05;
  Canvas c(640, 480);
  CHECK(encode_png(render_frame(c, f, Layers::all())) != ba);
}

TEST_CASE("png: writes atomically and says clearly when it cannot", "[render][png]") {
  const ScratchDir tmp("png_atomic");
  const std::filesystem::path p = tmp / "atomic.png";
  write_png(p, gradient(16, 16, false));
  CHECK(std::filesystem::file_size(p) > 0);
  for (const auto& e : std::filesystem::directory_iterator(p.parent_path()))
    CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
  const std::filesystem::path bad = tmp / "no-such-dir" / "x.png";
  try {
    write_png(bad, gradient(4, 4, false));
    FAIL("wrote into a missing directory");
  } catch (const RenderError& e) {
    const std::string what = e.what();
    CHECK(what.find(bad.string()) != std::string::npos);
    CHECK(what.find('\n') == std::string::npos);
  }
  CHECK_THROWS_AS(encode_png(Image{}), RenderError);
  CHECK_THROWS_AS(encode_png(gradient(4, 4, false), {.level = 0}), RenderError);
}
