// render::ui: the interactive inspector's control panel (`ratchet serve`), drawn with Dear ImGui
// widgets on a Canvas. The panel is plain data: the widgets edit InspectorControls in place and
// report one-frame actions (a button clicked); the caller feeds the pointer with
// Canvas::set_pointer() before begin() and reads the controls back after end().
//
// Threads: like every Canvas call, on the canvas's one thread (ImGui is not thread-safe).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "ratchet/render/canvas.h"
#include "ratchet/render/layers.h"
#include "ratchet/render/plot.h"

namespace ratchet::render::ui {

/// What the panel shows and edits.
struct InspectorControls {
  // [SECTION] edited by the widgets
  bool playing = false;
  int speed = 20;  ///< steps per frame (live) or cycles per frame (replay), 1..speed_max
  int speed_max = 5000;
  Layers layers;
  int cycle_index = 0;      ///< replay: index of the shown cycle in the recorded ones
  int cycle_count = 0;      ///< replay: recorded cycles; 0 = a live simulation (no time slider)
  std::string cycle_label;  ///< replay: what the slider shows for cycle_index ("cycle 4 (5/12)")

  // [SECTION] one-frame actions, set by the widgets (the caller clears them)
  bool step_clicked = false;
  bool deselect_clicked = false;

  // [SECTION] shown
  std::string title;                 ///< first line (scene, live or replay)
  std::vector<std::string> status;   ///< lines under it (stage, step, rates)
  bool can_play = true;              ///< false: the run ended (play and step are disabled)
  std::string selection;             ///< what is selected, "" for nothing
  const Plot* force_loop = nullptr;  ///< the selected contact's f_t against f_n (null: none)
  const Plot* xi_plot = nullptr;     ///< the selected contact's ξ(t) (null: none)

  /// Where each named widget was drawn in the last frame (canvas pixels): "play", "step",
  /// "speed", "layer:<name>", "fill", "cycle", "deselect". For scripts and tests.
  std::map<std::string, PixelRect> widgets;
};

/// The names of the layer toggles, in panel order (Layers fields: grains, walls, forces, sliding,
/// ratchet, strain, hud, scale, colour_bar).
const std::vector<std::string>& layer_names();
/// The toggle of layer `name` in `layers`; null for an unknown name.
bool* layer_flag(Layers& layers, const std::string& name);

/// Draws the panel as one window covering the whole canvas (between begin() and end()). Plots are
/// drawn with render::Plot into spaces the window reserves.
void draw_inspector_panel(Canvas& canvas, InspectorControls& controls);

}  // namespace ratchet::render::ui
