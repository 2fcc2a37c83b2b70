// Velocity Verlet for second-order equations with velocity-dependent forces.
//
// Step: x += h v + h²/2 a; v_half = v + h/2 a; forces are evaluated at the new x with the
// predicted velocity v_half + h/2 a (= v + h a, second-order consistent); then v = v_half + h/2 a_new.
// Without velocity-dependent forces this is the symplectic velocity Verlet.
#pragma once

namespace ratchet::verlet {

/// First half: position to t + h, velocity to the half step. Returns the predicted velocity.
template <class T>
inline T predict(T& x, T& v, const T& a, double h) {
  x += h * v + (h * h / 2.0) * a;
  v += (h / 2.0) * a;
  return v + (h / 2.0) * a;
}

/// Second half: velocity from the half step to t + h with the new acceleration.
template <class T>
inline void correct(T& v, T& a, const T& a_new, double h) {
  v += (h / 2.0) * a_new;
  a = a_new;
}

}  // namespace ratchet::verlet
