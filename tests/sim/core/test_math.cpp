// cos_sin (sim/core/math.h): the project's own cosine and sine, against long double references; and
// the vector forms of the per-grain loops (rotations, Gear-5 over arrays) against the scalar ones.
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "geometry/overlap_internal.h"
#include "ratchet/sim/core/math.h"
#include "world/gear_arrays.h"
#include "world/rotations.h"

namespace ratchet {
namespace {

// |v − ref| in units of the last place of ref rounded to double.
double ulps(double v, long double ref) {
  const double r = std::abs(static_cast<double>(ref));
  const double ulp = std::nextafter(r, std::numeric_limits<double>::infinity()) - r;
  return static_cast<double>(std::fabs(static_cast<long double>(v) - ref)) / ulp;
}

struct Worst {
  double rel = 0.0;  // in ulps, where |value| ≥ 1e-3
  double abs = 0.0;
  void check(double theta) {
    const CosSin cs = cos_sin(theta);
    const long double x = theta, rc = cosl(x), rs = sinl(x);
    if (std::fabs(rc) >= 1e-3L) rel = std::max(rel, ulps(cs.c, rc));
    if (std::fabs(rs) >= 1e-3L) rel = std::max(rel, ulps(cs.s, rs));
    abs =
        std::max({abs, static_cast<double>(std::fabs(cs.c - rc)), static_cast<double>(std::fabs(cs.s - rs))});
  }
};

}  // namespace

// long double (x87, 64-bit significand) sinl and cosl are 2¹¹ times finer than double: a
// reference whose own error is far below the tolerances. The tolerances are the method's (see
// math.h): the reduction r = θ − kπ/2 rounds once (½ ulp of r), the series adds about ½ ulp,
// and the quadrant fold none; 1.5 ulp is what grains' angles (|θ| ≤ 4) reach, 2.5 the largest
// angles before the fallback. Absolute errors stay within 2⁻⁵² + 2⁻⁵⁴ (a unit in the last place
// of 1, and a rounding).
TEST_CASE("cos_sin: within 1.5 ulp for grain angles and 2.5 ulp up to 8e5 rad", "[math]") {
  std::mt19937_64 rng(11);
  Worst small, large;
  std::uniform_real_distribution<double> grain(-4.0, 4.0), wide(-8e5, 8e5);
  for (int i = 0; i < 400000; ++i) small.check(grain(rng));
  for (int i = 0; i < 400000; ++i) large.check(wide(rng));
  INFO("grain angles: " << small.rel << " ulp, " << small.abs << " abs; up to 8e5: " << large.rel << " ulp");
  CHECK(small.rel <= 1.5);
  CHECK(large.rel <= 2.5);
  CHECK(std::max(small.abs, large.abs) <= 0x1.4p-52);
}

TEST_CASE("cos_sin: near the multiples of pi/2 a passing-through-zero value is off by at most 2^-60",
          "[math]") {
  // Where cos or sin passes through zero the reduction cancels: the absolute error is what counts
  // for a rotation (its entries are added to numbers of size 1).
  double worst = 0.0;
  for (int k = -20000; k <= 20000; ++k) {
    const double x = k * 1.5707963267948966;
    for (double theta : {x, std::nextafter(x, 1e9), std::nextafter(x, -1e9), x + 1e-9, x - 1e-12}) {
      const CosSin cs = cos_sin(theta);
      const long double rc = cosl(static_cast<long double>(theta)),
                        rs = sinl(static_cast<long double>(theta));
      const long double small = std::fabs(rc) < std::fabs(rs) ? std::fabs(cs.c - rc) : std::fabs(cs.s - rs);
      worst = std::max(worst, static_cast<double>(small));
    }
  }
  CHECK(worst <= 0x1p-60);
}

TEST_CASE("cos_sin: exact values, symmetry and the fallback beyond 8e5 rad", "[math]") {
  CHECK(cos_sin(0.0).c == 1.0);
  CHECK(cos_sin(0.0).s == 0.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double t = u(rng);
    const CosSin p = cos_sin(t), m = cos_sin(-t);
    REQUIRE(p.c == m.c);   // cos is even
    REQUIRE(p.s == -m.s);  // sin is odd
    REQUIRE(std::abs(p.c * p.c + p.s * p.s - 1.0) <= 4e-16);
  }
  for (double big : {8.5e5, -3e7, 1e300}) {
    CHECK(cos_sin(big).c == std::cos(big));
    CHECK(cos_sin(big).s == std::sin(big));
  }
  CHECK(std::isnan(cos_sin(std::numeric_limits<double>::quiet_NaN()).c));
  CHECK(std::isnan(cos_sin(std::numeric_limits<double>::infinity()).s));
}

}  // namespace ratchet

namespace ratchet {

TEST_CASE("rotations: four angles at a time give cos_sin's results bit for bit", "[math][simd]") {
  // The poses loop turns every grain's angle into a rotation four at a time in AVX2 registers; the
  // trajectories are bitwise reproducible across machines only if each lane is cos_sin exactly.
  if (!overlap_detail::avx2_enabled())
    WARN("this processor has no AVX2 (or RATCHET_SIMD=off): only the scalar form runs here");
  std::vector<double> theta;
  std::mt19937_64 rng(5);
  for (double scale : {1e-300, 1e-9, 1e-3, 0.5, 3.0, 100.0, 1e4, 8e5}) {
    std::uniform_real_distribution<double> u(-scale, scale);
    for (int i = 0; i < 4000; ++i) theta.push_back(u(rng));
  }
  // Around the multiples of π/4 (quadrant changes and the reduction's worst cases), and zeros.
  for (int m = -64; m <= 64; ++m) {
    double up = m * 0.78539816339744830962, down = up;
    for (int step = 0; step < 8; ++step) {  // eight floating-point neighbours on each side
      theta.push_back(up), theta.push_back(down);
      up = std::nextafter(up, 1e9), down = std::nextafter(down, -1e9);
    }
  }
  theta.insert(theta.end(), {0.0, -0.0, 8e5, -8e5});
  // Groups with an angle beyond the reduced range go to the scalar function, the others not.
  theta.insert(theta.end(), {0.1, 2e6, 0.3, 0.4, std::numeric_limits<double>::quiet_NaN(), 1.0, 2.0, 3.0,
                             std::numeric_limits<double>::infinity(), 0.5, 0.6, 0.7, 0.25});
  std::vector<Rot> fast(theta.size()), slow(theta.size());
  detail::rotations(theta.data(), theta.size(), fast.data());
  detail::rotations_scalar(theta.data(), theta.size(), slow.data());
  long differ = 0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    const Rot ref = Rot::from_angle(theta[i]);
    const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
    const bool same = bits(fast[i].c) == bits(ref.c) && bits(fast[i].s) == bits(ref.s) &&
                      bits(slow[i].c) == bits(ref.c) && bits(slow[i].s) == bits(ref.s);
    if (!same && differ++ < 5) UNSCOPED_INFO("theta = " << theta[i] << " (index " << i << ")");
  }
  CHECK(differ == 0);
  CHECK(theta.size() > 32000);
  CHECK(theta.size() % 4 != 0);  // a tail shorter than four
}

TEST_CASE("Gear-5 over arrays: the vector loops give one gear5 call per element bit for bit",
          "[math][simd]") {
  // The grains' predictor and corrector run four doubles a register where the processor has AVX2;
  // trajectories stay bitwise reproducible across machines only if each element is computed as
  // gear5.h writes it (no FMA, no reordering). Lengths around the register widths leave every
  // kind of tail; the values span many magnitudes and signs, so that a fused or reassociated
  // operation rounds differently somewhere.
  if (!overlap_detail::avx2_enabled())
    WARN("this processor has no AVX2 (or RATCHET_SIMD=off): only the baseline loops run here");
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0), exponent(-12.0, 6.0);
  auto value = [&] { return mantissa(rng) * std::pow(10.0, exponent(rng)); };
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  long compared = 0, differ = 0;
  // Walking down (World::Impl::walks_down: a line of 8 at a time from the top) as well as up.
  for (const bool down : {false, true})
    for (const double h : {1e-3, 0.0123, 0.5})
      for (const std::size_t m :
           {std::size_t{0}, std::size_t{1}, std::size_t{3}, std::size_t{4}, std::size_t{5}, std::size_t{7},
            std::size_t{8}, std::size_t{9}, std::size_t{15}, std::size_t{16}, std::size_t{17},
            std::size_t{33}, std::size_t{1200}}) {
        std::vector<std::vector<double>> in(7, std::vector<double>(m));
        for (auto& arr : in)
          for (double& x : arr) x = value();
        const gear5::Predictor pred(h);
        const gear5::Corrector cor(h);
        // The reference: one call per element. Then the dispatching and the baseline loops.
        auto ref = in, fast = in, base = in;
        for (std::size_t k = 0; k < m; ++k) {
          pred.apply(ref[0][k], ref[1][k], ref[2][k], ref[3][k], ref[4][k], ref[5][k]);
          cor.apply(ref[0][k], ref[1][k], ref[2][k], ref[3][k], ref[4][k], ref[5][k], ref[6][k]);
        }
        detail::gear_predict_all(fast[0].data(), fast[1].data(), fast[2].data(), fast[3].data(),
                                 fast[4].data(), fast[5].data(), m, down, pred);
        detail::gear_correct_all(fast[0].data(), fast[1].data(), fast[2].data(), fast[3].data(),
                                 fast[4].data(), fast[5].data(), fast[6].data(), m, down, cor);
        detail::gear_predict_all_baseline(base[0].data(), base[1].data(), base[2].data(), base[3].data(),
                                          base[4].data(), base[5].data(), m, down, pred);
        detail::gear_correct_all_baseline(base[0].data(), base[1].data(), base[2].data(), base[3].data(),
                                          base[4].data(), base[5].data(), base[6].data(), m, down, cor);
        for (std::size_t a = 0; a < 6; ++a)
          for (std::size_t k = 0; k < m; ++k) {
            ++compared;
            if (bits(fast[a][k]) != bits(ref[a][k]) || bits(base[a][k]) != bits(ref[a][k])) {
              if (differ++ < 5)
                UNSCOPED_INFO("h = " << h << ", m = " << m << (down ? ", down" : ", up") << ", array " << a
                                     << ", element " << k);
            }
          }
      }
  CHECK(differ == 0);
  CHECK(compared > 40000);
}

}  // namespace ratchet
