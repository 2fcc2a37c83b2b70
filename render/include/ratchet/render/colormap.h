// Colour maps for quantities: perceptually uniform viridis for magnitudes, Moreland's cool–warm
// diverging map for signed quantities (centred on 0).
#pragma once

#include "ratchet/render/canvas.h"

namespace ratchet::render {

enum class Colormap {
  kViridis,   ///< sequential, perceptually uniform (matplotlib's default)
  kCoolWarm,  ///< diverging blue–grey–red, for signed values
};

/// The colour at t in [0, 1] (clamped; NaN gives the lowest colour).
Color colormap(Colormap map, double t);

}  // namespace ratchet::render
