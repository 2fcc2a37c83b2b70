// Gear-5 over arrays: the grains' predictor and corrector, every element by gear5's operations.
#pragma once

#include <cstddef>

#include "ratchet/sim/integrate/gear5.h"

namespace ratchet::detail {

/// gear5::Predictor::apply on elements 0 … m−1 of the six arrays (an array of Vec2 is 2n doubles):
/// the same operations in the same order per element, so the bits of one call per element. On a
/// processor with AVX2 (and RATCHET_SIMD not "off") the loop runs four elements at a time (no
/// FMA: each lane rounds as the scalar code does). `down`: the elements from the last to the
/// first, a line of 8 at a time (World::Impl::walks_down); the same bits.
void gear_predict_all(double* x, double* v, double* a, double* b, double* c, const double* d, std::size_t m,
                      bool down, const gear5::Predictor& pred);

/// gear5::Corrector::apply on elements 0 … m−1, a_new the new accelerations; as above.
void gear_correct_all(double* x, double* v, double* a, double* b, double* c, double* d, const double* a_new,
                      std::size_t m, bool down, const gear5::Corrector& cor);

/// The same loops built for the baseline instruction set alone: the reference for the tests.
void gear_predict_all_baseline(double* x, double* v, double* a, double* b, double* c, const double* d,
                               std::size_t m, bool down, const gear5::Predictor& pred);
void gear_correct_all_baseline(double* x, double* v, double* a, double* b, double* c, double* d,
                               const double* a_new, std::size_t m, bool down, const gear5::Corrector& cor);

}  // namespace ratchet::detail
