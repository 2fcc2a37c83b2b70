// The inside of a Canvas: the OSMesa context, the ImGui context and its fonts. Private to render/.
#pragma once

#include <GL/osmesa.h>
#include <imgui.h>

#include <mutex>
#include <optional>
#include <vector>

#include "ratchet/render/canvas.h"

namespace ratchet::render {

/// One baked size of the UI font in the context's atlas.
struct BakedFont {
  float size = 0.0f;  ///< pixel height it was rasterised at
  ImFont* font = nullptr;
};

/// Adds the fonts to `atlas` (DejaVu Sans at several sizes, or ImGui's default font when the file
/// is missing). Returns them by increasing size; sets `truetype`.
std::vector<BakedFont> add_fonts(ImFontAtlas& atlas, bool& truetype);
/// The baked font to draw text of height `size` with: the smallest one at least that large (text is
/// scaled down a little, never up, except beyond the largest size).
const BakedFont& pick_font(const std::vector<BakedFont>& fonts, double size);

struct Canvas::Impl {
  int width = 0, height = 0;
  Theme theme = Theme::kLight;
  OSMesaContext gl = nullptr;
  std::vector<std::uint8_t> color_buffer;  // OSMesa renders here; read back with glReadPixels
  ImGuiContext* imgui = nullptr;
  std::vector<BakedFont> fonts;
  bool truetype = false;
  bool backend_ready = false;
  ImDrawList* draw = nullptr;          // the frame's draw list, between begin() and end()
  std::unique_lock<std::mutex> frame;  // the process-wide frame lock, held between begin() and end()
  std::vector<ImVec2> scratch;         // points converted to ImGui's floats
  Canvas::FrameStats stats;
  std::optional<Canvas::Pointer> pointer;  // for the next begin() (set_pointer)

  void make_current();
};

}  // namespace ratchet::render
