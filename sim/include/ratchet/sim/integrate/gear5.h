// Gear's fifth-order predictor–corrector for second-order equations (MODEL.md, Integrators), on
// unscaled derivatives: x, v = x', a = x'', and the third to fifth derivatives b, c, d.
//
// Predictor: the Taylor series to fifth order. Corrector: with δ = (a(x_p, v_p) − a_p)·h²/2 the
// scaled derivatives r_k = h^k/k! x^(k) move by c_k δ, c = (3/16, 251/360, 1, 11/18, 1/6, 1/60),
// the standard values for forces that depend on velocity. Templated on the value type so that the
// same code advances Vec2 positions, angles and wall coordinates.
#pragma once

namespace ratchet::gear5 {

/// The Taylor series advanced by h, with the step's fractions h/k computed once (a loop over many
/// values then has no division in it).
struct Predictor {
  double h, h2, h3, h4, h5;  ///< h and h/2 … h/5
  explicit Predictor(double step) : h(step), h2(step / 2.0), h3(step / 3.0), h4(step / 4.0), h5(step / 5.0) {}

  template <class T>
  void apply(T& x, T& v, T& a, T& b, T& c, const T& d) const {
    x += h * (v + h2 * (a + h3 * (b + h4 * (c + h5 * d))));
    v += h * (a + h2 * (b + h3 * (c + h4 * d)));
    a += h * (b + h2 * (c + h3 * d));
    b += h * (c + h2 * d);
    c += h * d;
  }
};

/// Advances the Taylor series by h (in place).
template <class T>
inline void predict(T& x, T& v, T& a, T& b, T& c, const T& d, double h) {
  Predictor(h).apply(x, v, a, b, c, d);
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
