// The inspector's control panel: Dear ImGui widgets in one window over the whole canvas; the
// selected contact's plots are render::Plot figures drawn into spaces the window reserves (the
// window has no background of its own, so the canvas's background draw list shows through).
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "ratchet/render/ui.h"

namespace ratchet::render::ui {

namespace {

constexpr float kFontSize = 14.0f;  // the panel's text height (unit: px)

struct LayerToggle {
  const char* name;
  const char* label;
  bool Layers::*flag;
};
constexpr LayerToggle kToggles[] = {
    {"grains", "grains", &Layers::grains},
    {"walls", "walls", &Layers::walls},
    {"forces", "force chains", &Layers::forces},
    {"sliding", "sliding", &Layers::sliding},
    {"ratchet", "ratchet arrows", &Layers::ratchet},
    {"strain", "strain set", &Layers::strain_set},
    {"hud", "HUD", &Layers::hud},
    {"scale", "scale bar", &Layers::scale_bar},
    {"colour_bar", "colour bar", &Layers::colour_bar},
};

constexpr GrainFill kFills[] = {GrainFill::kNone, GrainFill::kRotation, GrainFill::kDisplacement,
                                GrainFill::kCoordination, GrainFill::kMeanStress};

ImFont* panel_font() {
  ImFont* best = nullptr;
  for (ImFont* f : ImGui::GetIO().Fonts->Fonts)
    if (!best || std::abs(f->FontSize - kFontSize) < std::abs(best->FontSize - kFontSize)) best = f;
  return best;
}

// The last item's rectangle, under `name`.
void record(InspectorControls& c, const std::string& name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  c.widgets[name] = PixelRect{a.x, a.y, b.x, b.y};
}

// A space of `height` px across the window, with a plot drawn into it (or a note when empty).
void plot_space(Canvas& canvas, const Plot* plot, float height, const char* empty_note) {
  const float width = ImGui::GetContentRegionAvail().x;
  ImGui::Dummy(ImVec2(width, height));
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  const PixelRect r{a.x, a.y, b.x, b.y};
  if (plot && !plot->series.empty() && !plot->series.front().x.empty()) {
    plot->draw(canvas, r);
  } else {
    canvas.rect(r.inset(1.0), canvas.colors().grid, 1.0);
    canvas.text({0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1)}, empty_note, canvas.colors().muted, kFontSize,
                Align::kCenter, Align::kCenter);
  }
}

}  // namespace

const std::vector<std::string>& layer_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const LayerToggle& t : kToggles) n.emplace_back(t.name);
    return n;
  }();
  return names;
}

bool* layer_flag(Layers& layers, const std::string& name) {
  for (const LayerToggle& t : kToggles)
    if (name == t.name) return &(layers.*t.flag);
  return nullptr;
}

void draw_inspector_panel(Canvas& canvas, InspectorControls& c) {
  if (!canvas.in_frame()) throw std::logic_error("draw_inspector_panel outside begin()/end()");
  // Rebuilt every frame, except the combo's own rectangle, which is recorded while it is closed.
  const auto fill = c.widgets.find("fill");
  const std::optional<PixelRect> fill_rect =
      fill != c.widgets.end() ? std::optional(fill->second) : std::nullopt;
  c.widgets.clear();
  if (fill_rect) c.widgets["fill"] = *fill_rect;
  if (canvas.theme() == Theme::kLight)
    ImGui::StyleColorsLight();
  else
    ImGui::StyleColorsDark();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowPadding = ImVec2(10, 10);
  style.ItemSpacing = ImVec2(8, 5);
  style.FrameRounding = 3.0f;

  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(static_cast<float>(canvas.width()), static_cast<float>(canvas.height())));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoResize |
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBackground |
                                 ImGuiWindowFlags_NoBringToFrontOnFocus;
  ImFont* font = panel_font();
  if (font) ImGui::PushFont(font);
  ImGui::Begin("inspector", nullptr, flags);

  // Title and status.
  ImGui::TextUnformatted(c.title.c_str());
  for (const std::string& line : c.status) ImGui::TextDisabled("%s", line.c_str());
  ImGui::Separator();

  // Transport: play / pause, single step, speed.
  ImGui::BeginDisabled(!c.can_play);
  if (ImGui::Button(c.playing ? "  Pause  " : "  Play  ")) c.playing = !c.playing;
  record(c, "play");
  ImGui::SameLine();
  if (ImGui::Button(c.cycle_count > 0 ? "Next cycle" : "Step")) c.step_clicked = true;
  record(c, "step");
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1.0f);
  ImGui::SliderInt("##speed", &c.speed, 1, std::max(2, c.speed_max),
                   c.cycle_count > 0 ? "%d cycles/frame" : "%d steps/frame", ImGuiSliderFlags_Logarithmic);
  c.speed = std::clamp(c.speed, 1, std::max(1, c.speed_max));
  record(c, "speed");
  if (c.cycle_count > 0) {
    // The time slider of a recorded run: its label is the caller's (a literal, no '%' kept).
    std::string label = c.cycle_label;
    std::erase(label, '%');
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderInt("##cycle", &c.cycle_index, 0, std::max(0, c.cycle_count - 1), label.c_str());
    c.cycle_index = std::clamp(c.cycle_index, 0, std::max(0, c.cycle_count - 1));
    record(c, "cycle");
  }
  ImGui::Separator();

  // Layers, two columns, and the grain fill.
  ImGui::TextUnformatted("Layers");
  const float column = 0.5f * ImGui::GetContentRegionAvail().x;
  int k = 0;
  for (const LayerToggle& t : kToggles) {
    if (k++ % 2 == 1) ImGui::SameLine(column + style.WindowPadding.x);
    ImGui::Checkbox(t.label, &(c.layers.*t.flag));
    record(c, std::string("layer:") + t.name);
  }
  ImGui::SetNextItemWidth(-1.0f);
  const bool open =
      ImGui::BeginCombo("##fill", (std::string("colour by: ") + to_string(c.layers.fill)).c_str());
  if (!open) record(c, "fill");  // open, the last item is the list's window
  if (open) {
    for (GrainFill f : kFills) {
      if (ImGui::Selectable(to_string(f), f == c.layers.fill)) c.layers.fill = f;
      record(c, std::string("fill:") + to_string(f));
    }
    ImGui::EndCombo();
  }
  ImGui::Separator();

  // The selection and its plots.
  if (c.selection.empty()) {
    ImGui::TextDisabled("Click a grain or a contact in the frame to select it.");
  } else {
    ImGui::TextWrapped("%s", c.selection.c_str());
    if (ImGui::SmallButton("Clear selection")) c.deselect_clicked = true;
    record(c, "deselect");
  }
  const float room = ImGui::GetContentRegionAvail().y;
  if (room > 80.0f) {
    const float h = std::max(40.0f, 0.5f * (room - style.ItemSpacing.y));
    plot_space(canvas, c.force_loop, h, "force loop: select a contact");
    plot_space(canvas, c.xi_plot, h, "ξ(t): select a contact");
  }

  ImGui::End();
  if (font) ImGui::PopFont();
}

}  // namespace ratchet::render::ui
