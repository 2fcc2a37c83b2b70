// Whether this build steps a cached state as the build that cached it did: the line the caches of
// prepared states (`bench step`, `bench render`, `bench accuracy`) keep in their keys.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "ratchet/sim/world/scene_def.h"

namespace ratchet::app {

/// For `state` (World::save_state() of a World of `scene`): "after N steps 0x…\n", the state hash
/// after a few steps from it on one thread, which any change to the model's arithmetic moves.
/// A state that does not restore or fails in those steps gives hash 0.
std::string state_check_line(const SceneDef& scene, std::span<const std::uint8_t> state);

}  // namespace ratchet::app
