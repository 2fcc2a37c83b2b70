// Shared between the world layers (layers.cpp) and the side panel (panel.cpp).
#pragma once

#include <utility>

#include "ratchet/render/layers.h"

namespace ratchet::render {

constexpr double kWallBand = 0.3;       // drawn thickness of a wall beyond its line (unit: ℓ)
constexpr double kMaxForceWidth = 4.0;  // force lines are capped at this many times the nominal width
constexpr double kMinForceWidth = 0.2;  // below this width (px) a contact is not drawn

Color fill_color(GrainFill fill, double value, std::pair<double, double> range);
double sliding_marker_radius(const FrameLayout& lay);  // px
double arrow_width(const FrameLayout& lay);            // px
/// A straight arrow with a filled triangular head at `to`; nothing when shorter than a pixel.
void draw_arrow(Canvas& c, PixelPos from, PixelPos to, Color col, double width);
void draw_panel(Canvas& c, const Frame& frame, const Layers& layers, const FrameLayout& lay);

}  // namespace ratchet::render
