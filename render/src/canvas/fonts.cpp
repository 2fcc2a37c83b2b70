// The UI font: DejaVu Sans baked at a few pixel sizes into the canvas's ImGui atlas, with the
// glyphs a DEM figure needs (Latin, Greek, sub/superscripts, ℓ, arrows, math operators).
#include <filesystem>

#include "canvas_impl.h"

namespace ratchet::render {

namespace {

constexpr const char* kFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

// Baked heights (unit: px). Text is drawn with the nearest baked size at or above the request and
// scaled down by at most ~30 %, which keeps glyphs sharp from 10 px to ~100 px.
constexpr float kSizes[] = {11.0f, 14.0f, 18.0f, 24.0f, 32.0f, 44.0f, 60.0f, 84.0f};

// Pairs of inclusive code-point ranges, zero-terminated (ImGui's format).
constexpr ImWchar kRanges[] = {
    0x0020, 0x00FF,  // Basic Latin, Latin-1 (°, ±, ·, ×, µ, ², ³)
    0x0391, 0x03C9,  // Greek (σ, γ, Φ, ξ, μ, Δ, …)
    0x2010, 0x2027,  // dashes, bullets, …
    0x2070, 0x209C,  // superscripts and subscripts
    0x2113, 0x2113,  // ℓ
    0x2190, 0x2193,  // arrows
    0x2200, 0x22FF,  // math operators (−, √, ∞, ≈, ≤, ≥, ⋅)
    0,
};

}  // namespace

std::vector<BakedFont> add_fonts(ImFontAtlas& atlas, bool& truetype) {
  std::vector<BakedFont> fonts;
  std::error_code ec;
  truetype = std::filesystem::exists(kFontPath, ec);
  if (truetype) {
    for (float size : kSizes) {
      ImFontConfig cfg;
      cfg.OversampleH = size < 30.0f ? 2 : 1;  // horizontal sub-pixel positioning where it shows
      cfg.OversampleV = 1;
      cfg.PixelSnapH = false;
      ImFont* f = atlas.AddFontFromFileTTF(kFontPath, size, &cfg, kRanges);
      if (!f) {
        truetype = false;
        break;
      }
      fonts.push_back({size, f});
    }
  }
  if (!truetype) {
    atlas.Clear();
    fonts.clear();
    ImFontConfig cfg;
    cfg.SizePixels = 13.0f;
    fonts.push_back({13.0f, atlas.AddFontDefault(&cfg)});
  }
  return fonts;
}

const BakedFont& pick_font(const std::vector<BakedFont>& fonts, double size) {
  for (const BakedFont& f : fonts)
    if (f.size >= size * 0.97) return f;
  return fonts.back();
}

}  // namespace ratchet::render
