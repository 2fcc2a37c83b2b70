// Creating a World in a test: a failed creation fails the test with its one-line reason.
#pragma once

#include <catch2/catch.hpp>

#include "ratchet/sim/world/world.h"

namespace ratchet::testing {

inline World make_world(const SceneDef& s) {
  Result<World> w = World::create(s);
  INFO(w.error());
  REQUIRE(w.ok());
  return std::move(w).value();
}

}  // namespace ratchet::testing
