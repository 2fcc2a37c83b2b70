// Floating-point traps for the code under test (as Jolt does in its tests): a NaN, a division by
// zero or an overflow then fails the test where it is born. Scoped, because CGAL's interval
// arithmetic overflows on purpose.
#pragma once

#include <cfenv>

namespace ratchet::testing {

class FpeTrap {
 public:
  FpeTrap() {
    std::feclearexcept(FE_ALL_EXCEPT);
    feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  }
  ~FpeTrap() {
    fedisableexcept(FE_ALL_EXCEPT);
    std::feclearexcept(FE_ALL_EXCEPT);
  }
  FpeTrap(const FpeTrap&) = delete;
  FpeTrap& operator=(const FpeTrap&) = delete;
};

/// Runs f with the traps on.
template <class F>
auto trapped(F&& f) {
  FpeTrap guard;
  return f();
}

}  // namespace ratchet::testing
