// Drawing a sim::Frame: grains, walls, force chains, sliding contacts, ratchet arrows, the strain
// set, and a side panel with the HUD, the colour bar and a scale bar. Each layer is switched on or
// off in Layers.
//
// Conventions (fixed here, documented in the README):
//   force chains  for a grain–grain contact, the path centroid i → contact point → centroid j (it
//                 passes through the contact point and joins the two centroids); for a grain–wall
//                 contact, centroid → contact point. Width = force_width × |f_n| / ⟨|f_n|⟩, the
//                 mean over the frame's grain–grain contacts.
//   ratchet       an arrow u = ratchet_gain · Δξ_cycle · t at the contact point (t = ẑ × n, the
//                 paper's Fig. 4 with gain 500); contacts whose Δξ_cycle is NaN are skipped.
#pragma once

#include <array>
#include <optional>
#include <utility>
#include <vector>

#include "ratchet/render/canvas.h"
#include "ratchet/sim/frame.h"

namespace ratchet::render {

/// What a grain's fill colour shows.
enum class GrainFill {
  kNone,          ///< the theme's plain grain colour
  kRotation,      ///< angle − reference angle (unit: rad), diverging map centred on 0
  kDisplacement,  ///< |displacement| since the reference (unit: ℓ)
  kCoordination,  ///< grain–grain contacts
  kMeanStress,    ///< mean stress −tr σ / 2 (unit: k_n)
};
const char* to_string(GrainFill fill);

struct Layers {
  bool grains = true;  ///< outlines (and fills)
  GrainFill fill = GrainFill::kNone;
  /// Colour-scale range of the fill; when absent, fitted to this frame (see fill_range()). A
  /// sequence should fix it, so that colours mean the same in every frame.
  std::optional<std::pair<double, double>> fill_range;
  bool colour_bar = true;  ///< with a fill
  bool walls = true;
  bool forces = true;
  double force_width = 0.1;  ///< width of a chain carrying the reference |f_n| (unit: ℓ)
  /// The |f_n| drawn force_width wide (unit: k_n ℓ); when absent, this frame's mean grain–grain
  /// |f_n|. A sequence should fix it, so that a wider chain means a larger force in every frame.
  std::optional<double> force_reference;
  /// The world rectangle {xmin, ymin, xmax, ymax} the view fits (unit: ℓ); when absent, this
  /// frame's bounds. A sequence should fix it (the union of its frames'), so that a grain that
  /// moves is seen to move, not the view to zoom after it.
  std::optional<std::array<double, 4>> view_bounds;
  /// Without view_bounds: a rectangle the view holds besides the frame's bounds (unit: ℓ). For a
  /// sequence whose frames are not all known when the first is drawn (a run writing its frames):
  /// its first frame's bounds keep the view fixed while the grains stay inside them.
  std::optional<std::array<double, 4>> view_at_least;
  bool sliding = true;   ///< a marker at each contact at the Coulomb limit
  bool ratchet = false;  ///< per-cycle plastic-displacement arrows
  double ratchet_gain = 500.0;
  bool strain_set = true;  ///< outlines of the central strain set
  bool hud = true;
  bool scale_bar = true;

  /// Every layer on, grains filled by `fill`.
  static Layers all(GrainFill fill = GrainFill::kMeanStress);
};

/// Where a frame goes on the canvas: the world area (with the view that maps it) and the side panel
/// on the right (HUD, colour bar, scale bar), empty when no panel layer is on.
struct FrameLayout {
  View view;
  PixelRect world;
  PixelRect box;  ///< the frame's bounds (walls drawn included) in pixels; world layers are clipped to it
  PixelRect panel;
  double text_size = 16.0;  ///< HUD text height (unit: px)
};
FrameLayout frame_layout(const Canvas& canvas, const Frame& frame, const Layers& layers);

/// Per-grain values of a fill (empty for kNone).
std::vector<double> grain_values(const Frame& frame, GrainFill fill);
/// The colour-scale range: layers.fill_range if set, otherwise fitted to the values — [−m, m]
/// with m the 99th percentile of |value| for rotation, [min(0, lowest), 99th percentile] for the
/// magnitudes (one extreme grain does not wash out the rest; the colour bar marks values beyond),
/// the maximum instead of the percentile for coordination and for fewer than 100 grains.
std::pair<double, double> fill_range(const std::vector<double>& values, GrainFill fill, const Layers& layers);

/// ⟨|f_n|⟩ over the frame's grain–grain contacts (over its wall contacts when it has no other; 0
/// without contacts): the force drawn Layers::force_width wide unless force_reference is set.
double mean_normal_force(const Frame& frame);

/// Draws the frame into an open canvas frame (between begin() and end()).
void draw_frame(Canvas& canvas, const Frame& frame, const Layers& layers);
/// begin(), draw_frame(), end().
Image render_frame(Canvas& canvas, const Frame& frame, const Layers& layers);

}  // namespace ratchet::render
