// Packing measurements of a World (MODEL.md, Measurements): box, volume fraction Φ, coordination
// number Z, sliding fraction n_s, the applied and measured stresses.
#pragma once

#include "ratchet/sim/core/math.h"

namespace ratchet {

class World;

struct PackingReading {
  double width = 0.0, height = 0.0;  ///< box between the wall lines (unit: ℓ)
  double box_area = 0.0;             ///< V_b (unit: ℓ²)
  double grain_area = 0.0;           ///< V_p, total grain area (unit: ℓ²)
  /// V_0: grain–grain overlap areas (covered twice) plus grain–wall overlaps (outside the box).
  double overlap_area = 0.0;
  double phi = 0.0;  ///< Φ = (V_p − V_0)/V_b
  int grains = 0;
  int contacts = 0;               ///< N_c, grain–grain
  int sliding = 0;                ///< N_s, grain–grain contacts at the Coulomb limit
  double coordination = 0.0;      ///< Z = 2 N_c / N_p
  double sliding_fraction = 0.0;  ///< n_s = N_s / N_c (0 without contacts)
};

/// Needs all four walls (the box); reports the forces and memory of the World's last step.
PackingReading measure_packing(const World& world);

}  // namespace ratchet
