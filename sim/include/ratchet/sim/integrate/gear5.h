// Gear's fifth-order predictor–corrector for second-order equations (MODEL.md, Integrators), on
// unscaled derivatives: x, v = x', a = x'', and the third to fifth derivatives b, c, d.
//
// Predictor: the Taylor series to fifth order. Corrector: with δ = (a(x_p, v_p) − a_p)·h²/2 the
// scaled derivatives r_k = h^k/k! x^(k) move by c_k δ, c = (3/16, 251/360, 1, 11/18, 1/6, 1/60),
// the standard values for forces that depend on velocity. Templated on the value type so that the
// same code advances Vec2 positions, angles and wall coordinates.
#pragma once

namespace ratchet::gear5 {

/// Advances the Taylor series by h (in place).
template <class T>
inline void predict(T& x, T& v, T& a, T& b, T& c, const T& d, double h) {
  x += h * (v + (h / 2.0) * (a + (h / 3.0) * (b + (h / 4.0) * (c + (h / 5.0) * d))));
  v += h * (a + (h / 2.0) * (b + (h / 3.0) * (c + (h / 4.0) * d)));
  a += h * (b + (h / 2.0) * (c + (h / 3.0) * d));
  b += h * (c + (h / 2.0) * d);
  c += h * d;
}

/// Multipliers of (a_new − a_pred) for each derivative: c_k k!/h^k · h²/2.
struct Corrector {
  double x, v, b, c, d;
  explicit Corrector(double h)
      : x(3.0 / 16.0 * h * h / 2.0),
        v(251.0 / 360.0 * h / 2.0),
        b(11.0 / 18.0 * 3.0 / h),
        c(1.0 / 6.0 * 12.0 / (h * h)),
        d(1.0 / 60.0 * 60.0 / (h * h * h)) {}

  template <class T>
  void apply(T& x_, T& v_, T& a_, T& b_, T& c_, T& d_, const T& a_new) const {
    const T delta = a_new - a_;
    x_ += x * delta;
    v_ += v * delta;
    a_ = a_new;  // c_2 = 1
    b_ += b * delta;
    c_ += c * delta;
    d_ += d * delta;
  }
};

}  // namespace ratchet::gear5
