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

/// Ratchet arrows up to `longest` ℓ at `gain`, in a box `width` ℓ wide: when they run over a quarter
/// of the width (the paper's gain fits its slow cycles, not a faster or smaller sample), the words
/// "arrows up to … of the box's width<note>; --gain G keeps them under W l", G the gain that keeps
/// them under a tenth of it; "" otherwise.
std::string long_arrows(double longest, double width, double gain, std::string_view note = "");

}  // namespace ratchet::app
