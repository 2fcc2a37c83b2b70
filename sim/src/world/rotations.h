// The grains' rotations from their angles, four at a time where the processor allows.
#pragma once

#include <cstddef>

#include "ratchet/sim/core/math.h"

namespace ratchet::detail {

/// q[i] = Rot::from_angle(theta[i]) for i < n, bit for bit: on a processor with AVX2 (and
/// RATCHET_SIMD not "off") four angles at a time, cos_sin's operations lane by lane in its order (no
/// FMA); a group of four with an angle outside cos_sin's reduced range takes the scalar function.
void rotations(const double* theta, std::size_t n, Rot* q);

/// The same by the scalar cos_sin alone: the reference the vector form is tested against.
void rotations_scalar(const double* theta, std::size_t n, Rot* q);

}  // namespace ratchet::detail
