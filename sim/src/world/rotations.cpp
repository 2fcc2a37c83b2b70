// Rot::from_angle over arrays of angles: cos_sin (math.h) in AVX2 registers, four lanes at a time.
// Each lane does cos_sin's operations in its order, the quadrant's swap and signs by the same bit
// operations on 64-bit lanes, so the results are bitwise the scalar function's (tested).
#include "world/rotations.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include "geometry/overlap_internal.h"  // avx2_enabled(): the processor check and RATCHET_SIMD

namespace ratchet::detail {

void rotations_scalar(const double* theta, std::size_t n, Rot* q) {
  for (std::size_t i = 0; i < n; ++i) q[i] = Rot::from_angle(theta[i]);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

namespace {

#define RATCHET_AVX2_TRIG __attribute__((target("avx2")))

using V4 = __m256d;

RATCHET_AVX2_TRIG inline V4 c(double v) {
  return _mm256_set1_pd(v);
}
RATCHET_AVX2_TRIG inline V4 add(V4 a, V4 b) {
  return _mm256_add_pd(a, b);
}
RATCHET_AVX2_TRIG inline V4 sub(V4 a, V4 b) {
  return _mm256_sub_pd(a, b);
}
RATCHET_AVX2_TRIG inline V4 mul(V4 a, V4 b) {
  return _mm256_mul_pd(a, b);
}

// cos_sin of four angles, or false (nothing written) when one of them is outside |θ| ≤ 8e5 or NaN.
RATCHET_AVX2_TRIG bool cos_sin4(const double* theta_in, Rot* q) {
  const V4 theta = _mm256_loadu_pd(theta_in);
  const V4 magnitude = _mm256_andnot_pd(_mm256_set1_pd(-0.0), theta);
  if (_mm256_movemask_pd(_mm256_cmp_pd(magnitude, _mm256_set1_pd(8e5), _CMP_LE_OQ)) != 0xF) return false;
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kP1 = 0x1.921fb544p0;
  constexpr double kP2 = 0x1.0b4611a6p-34;
  constexpr double kP3 = 0x1.3198a2e037073p-69;
  constexpr double kShift = 0x1.8p52;
  const V4 t = add(mul(theta, c(kTwoOverPi)), c(kShift));
  const V4 k = sub(t, c(kShift));
  const __m256i quadrant = _mm256_and_si256(_mm256_castpd_si256(t), _mm256_set1_epi64x(3));
  const V4 r = sub(sub(sub(theta, mul(k, c(kP1))), mul(k, c(kP2))), mul(k, c(kP3)));
  const V4 z = mul(r, r);
  const V4 z2 = mul(z, z), z4 = mul(z2, z2);
  const V4 ps =
      add(add(add(c(-1.0 / 6.0), mul(z, c(1.0 / 120.0))),
              mul(z2, add(c(-1.0 / 5040.0), mul(z, c(1.0 / 362880.0))))),
          mul(z4, add(add(c(-1.0 / 39916800.0), mul(z, c(1.0 / 6227020800.0))),
                      mul(z2, add(c(-1.0 / 1307674368000.0), mul(z, c(1.0 / 355687428096000.0)))))));
  const V4 pc =
      add(add(add(c(1.0 / 24.0), mul(z, c(-1.0 / 720.0))),
              mul(z2, add(c(1.0 / 40320.0), mul(z, c(-1.0 / 3628800.0))))),
          mul(z4, add(add(c(1.0 / 479001600.0), mul(z, c(-1.0 / 87178291200.0))),
                      mul(z2, add(c(1.0 / 20922789888000.0), mul(z, c(-1.0 / 6402373705728000.0)))))));
  const V4 sr = add(r, mul(mul(z, r), ps));
  const V4 hz = mul(c(0.5), z), w = sub(c(1.0), hz);
  const V4 cr = add(w, add(sub(sub(c(1.0), w), hz), mul(z2, pc)));
  const __m256i bs = _mm256_castpd_si256(sr), bc = _mm256_castpd_si256(cr);
  const __m256i one = _mm256_set1_epi64x(1), two = _mm256_set1_epi64x(2);
  const __m256i swap = _mm256_sub_epi64(_mm256_setzero_si256(), _mm256_and_si256(quadrant, one));
  const __m256i cb = _mm256_or_si256(_mm256_and_si256(bs, swap), _mm256_andnot_si256(swap, bc));
  const __m256i sb = _mm256_or_si256(_mm256_and_si256(bc, swap), _mm256_andnot_si256(swap, bs));
  const __m256i cos_bits =
      _mm256_xor_si256(cb, _mm256_slli_epi64(_mm256_and_si256(_mm256_add_epi64(quadrant, one), two), 62));
  const __m256i sin_bits = _mm256_xor_si256(sb, _mm256_slli_epi64(_mm256_and_si256(quadrant, two), 62));
  // (c0 s0 c1 s1), (c2 s2 c3 s3): Rot is {c, s}, four of them in 64 bytes.
  const V4 cv = _mm256_castsi256_pd(cos_bits), sv = _mm256_castsi256_pd(sin_bits);
  const V4 lo = _mm256_unpacklo_pd(cv, sv), hi = _mm256_unpackhi_pd(cv, sv);  // (c0 s0 c2 s2), (c1 s1 c3 s3)
  double* out = &q[0].c;
  _mm256_storeu_pd(out, _mm256_permute2f128_pd(lo, hi, 0x20));
  _mm256_storeu_pd(out + 4, _mm256_permute2f128_pd(lo, hi, 0x31));
  return true;
}

}  // namespace

void rotations(const double* theta, std::size_t n, Rot* q) {
  static_assert(sizeof(Rot) == 2 * sizeof(double), "Rot is {c, s}");
  std::size_t i = 0;
  if (overlap_detail::avx2_enabled())
    for (; i + 4 <= n; i += 4)
      if (!cos_sin4(theta + i, q + i)) rotations_scalar(theta + i, 4, q + i);
  rotations_scalar(theta + i, n - i, q + i);
}

#else

void rotations(const double* theta, std::size_t n, Rot* q) {
  rotations_scalar(theta, n, q);
}

#endif

}  // namespace ratchet::detail
