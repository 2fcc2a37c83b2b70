// render::Layers from layer and fill names (scene/frame_names.h): `ratchet render`'s --layers and
// --fill, and a scene's [output] frames_layers and frames_fill for `ratchet run`.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "ratchet/render/layers.h"

namespace ratchet::app {

/// Exactly the named layers on, grains filled by `fill`, ratchet arrows at `gain` (ℓ per ℓ of
/// plastic slip). Throws UsageError at the first unknown name: `<layers_what>: unknown layer "x"
/// (grains, …)` or `<fill_what>: "x" is not one of none, …`.
render::Layers frame_layers(const std::vector<std::string>& layers, const std::string& fill, double gain,
                            std::string_view layers_what = "--layers", std::string_view fill_what = "--fill");

}  // namespace ratchet::app
