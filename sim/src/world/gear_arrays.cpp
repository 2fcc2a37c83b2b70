// Gear-5 over arrays. Each loop is one inline function, built for the baseline instruction set
// and, on x86-64, for AVX2: GCC vectorises both (2 and 4 doubles a register), and since every
// element is computed by itself with the operations gear5.h writes, in their order and without
// contraction (-ffp-contract=off; the AVX2 build does not enable FMA), both give the same bits.
// bench step: the predictor and corrector are a Gear step's only per-grain arithmetic besides the
// poses.
#include "world/gear_arrays.h"

#include "geometry/overlap_internal.h"  // avx2_enabled(): the processor check and RATCHET_SIMD

namespace ratchet::detail {

namespace {

// `f(k)` for k = 0 … m−1, or, walking down, for k = m−1 … 0 by whole lines of 8 doubles from the
// top (each line's elements in ascending order, which the compiler vectorises as it does the
// ascending loop; counting down one element at a time, it reverses every register).
template <class F>
[[gnu::always_inline]] inline void each_element(std::size_t m, bool down, F&& f) {
  if (!down) {
    for (std::size_t k = 0; k < m; ++k) f(k);
    return;
  }
  std::size_t top = m;
  for (; top >= 8; top -= 8)
    for (std::size_t k = top - 8; k < top; ++k) f(k);
  while (top > 0) f(--top);
}

[[gnu::always_inline]] inline void predict_loop(double* __restrict x, double* __restrict v,
                                                double* __restrict a, double* __restrict b,
                                                double* __restrict c, const double* __restrict d,
                                                std::size_t m, bool down, const gear5::Predictor& pred) {
  const gear5::Predictor p = pred;  // a local copy: its fields stay in registers
  each_element(m, down, [&](std::size_t k) { p.apply(x[k], v[k], a[k], b[k], c[k], d[k]); });
}

[[gnu::always_inline]] inline void correct_loop(double* __restrict x, double* __restrict v,
                                                double* __restrict a, double* __restrict b,
                                                double* __restrict c, double* __restrict d,
                                                const double* __restrict a_new, std::size_t m, bool down,
                                                const gear5::Corrector& cor) {
  const gear5::Corrector q = cor;
  each_element(m, down, [&](std::size_t k) { q.apply(x[k], v[k], a[k], b[k], c[k], d[k], a_new[k]); });
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define RATCHET_GEAR_AVX2 1
__attribute__((target("avx2"))) void predict_avx2(double* __restrict x, double* __restrict v,
                                                  double* __restrict a, double* __restrict b,
                                                  double* __restrict c, const double* __restrict d,
                                                  std::size_t m, bool down, const gear5::Predictor& pred) {
  predict_loop(x, v, a, b, c, d, m, down, pred);
}
__attribute__((target("avx2"))) void correct_avx2(double* __restrict x, double* __restrict v,
                                                  double* __restrict a, double* __restrict b,
                                                  double* __restrict c, double* __restrict d,
                                                  const double* __restrict a_new, std::size_t m, bool down,
                                                  const gear5::Corrector& cor) {
  correct_loop(x, v, a, b, c, d, a_new, m, down, cor);
}
#endif

}  // namespace

void gear_predict_all_baseline(double* __restrict x, double* __restrict v, double* __restrict a,
                               double* __restrict b, double* __restrict c, const double* __restrict d,
                               std::size_t m, bool down, const gear5::Predictor& pred) {
  predict_loop(x, v, a, b, c, d, m, down, pred);
}

void gear_correct_all_baseline(double* __restrict x, double* __restrict v, double* __restrict a,
                               double* __restrict b, double* __restrict c, double* __restrict d,
                               const double* __restrict a_new, std::size_t m, bool down,
                               const gear5::Corrector& cor) {
  correct_loop(x, v, a, b, c, d, a_new, m, down, cor);
}

void gear_predict_all(double* __restrict x, double* __restrict v, double* __restrict a, double* __restrict b,
                      double* __restrict c, const double* __restrict d, std::size_t m, bool down,
                      const gear5::Predictor& pred) {
#ifdef RATCHET_GEAR_AVX2
  if (overlap_detail::avx2_enabled()) return predict_avx2(x, v, a, b, c, d, m, down, pred);
#endif
  gear_predict_all_baseline(x, v, a, b, c, d, m, down, pred);
}

void gear_correct_all(double* __restrict x, double* __restrict v, double* __restrict a, double* __restrict b,
                      double* __restrict c, double* __restrict d, const double* __restrict a_new,
                      std::size_t m, bool down, const gear5::Corrector& cor) {
#ifdef RATCHET_GEAR_AVX2
  if (overlap_detail::avx2_enabled()) return correct_avx2(x, v, a, b, c, d, a_new, m, down, cor);
#endif
  gear_correct_all_baseline(x, v, a, b, c, d, a_new, m, down, cor);
}

}  // namespace ratchet::detail
