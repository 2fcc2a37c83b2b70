// render::Layers from names (commands/frame_layers.h).
#include "commands/frame_layers.h"

#include <cstdio>

#include "commands/commands.h"
#include "scene/frame_names.h"

namespace ratchet::app {

std::string long_arrows(double longest, double width, double gain, std::string_view note) {
  if (!(width > 0.0) || !(longest > 0.25 * width)) return "";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "arrows up to %.3g l at gain %g, %.0f %% of the box's width%.*s; --gain %.2g keeps "
                "them under %.2g l",
                longest, gain, 100.0 * longest / width, static_cast<int>(note.size()), note.data(),
                gain * 0.1 * width / longest, 0.1 * width);
  return buf;
}

render::Layers frame_layers(const std::vector<std::string>& layers, const std::string& fill, double gain,
                            std::string_view layers_what, std::string_view fill_what) {
  render::Layers l;
  // In kFrameLayerNames' order; all off, then the named ones on.
  bool* const by_name[] = {&l.grains,  &l.walls,      &l.forces, &l.sliding,
                           &l.ratchet, &l.strain_set, &l.hud,    &l.scale_bar};
  static_assert(std::size(by_name) == kFrameLayerNames.size());
  for (bool* b : by_name) *b = false;
  for (const std::string& name : layers) {
    std::size_t k = 0;
    while (k < kFrameLayerNames.size() && kFrameLayerNames[k] != name) ++k;
    if (k == kFrameLayerNames.size())
      throw UsageError(std::string(layers_what) + ": unknown layer \"" + name + "\" (" +
                       join_names(kFrameLayerNames) + ")");
    *by_name[k] = true;
  }
  constexpr render::GrainFill kFills[] = {render::GrainFill::kNone, render::GrainFill::kRotation,
                                          render::GrainFill::kDisplacement, render::GrainFill::kCoordination,
                                          render::GrainFill::kMeanStress};
  static_assert(std::size(kFills) == kGrainFillNames.size());
  std::size_t f = 0;
  while (f < kGrainFillNames.size() && kGrainFillNames[f] != fill) ++f;
  if (f == kGrainFillNames.size())
    throw UsageError(std::string(fill_what) + ": \"" + fill + "\" is not one of " +
                     join_names(kGrainFillNames));
  l.fill = kFills[f];
  l.ratchet_gain = gain;
  return l;
}

}  // namespace ratchet::app
