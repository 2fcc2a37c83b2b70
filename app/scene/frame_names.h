// The names of the frame layers and grain fills, shared by `ratchet render` (--layers, --fill) and
// a scene's [output] frames_layers and frames_fill, so that the two always take the same words.
// Header-only: the scene loader checks names without linking the renderer.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace ratchet::app {

/// Frame layers in drawing order (render::Layers: grains, walls, forces, sliding, ratchet,
/// strain_set, hud, scale_bar).
inline constexpr std::array<std::string_view, 8> kFrameLayerNames = {"grains",  "walls",  "forces", "sliding",
                                                                     "ratchet", "strain", "hud",    "scale"};
/// Grain fills (render::GrainFill: kNone, kRotation, kDisplacement, kCoordination, kMeanStress).
inline constexpr std::array<std::string_view, 5> kGrainFillNames = {"none", "rotation", "displacement",
                                                                    "coordination", "stress"};

/// The default of --layers and of frames_layers: every layer.
inline std::vector<std::string> default_frame_layers() {
  return {kFrameLayerNames.begin(), kFrameLayerNames.end()};
}

/// "a, b, c".
template <std::size_t N>
std::string join_names(const std::array<std::string_view, N>& names) {
  std::string out;
  for (const std::string_view n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

}  // namespace ratchet::app
