// The compressed sample the benchmarks measure on: a scene's preparation (the stages of its
// [protocol] before cycling, or a number of steps for a scene without one), cached in a directory
// so that `bench step`, `bench render` and others prepare it once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

/// The prepared World: from `cache_dir` if a cache of this scene file's preparation is there and
/// this build steps it as the build that wrote it did (a key file beside the state says so),
/// otherwise prepared (2 threads; progress on stdout) and cached. With a [protocol] the World ends with the
/// loads of the start of cycling. Throws std::runtime_error (exit 1) on a numerical failure.
World prepared_state(const SceneFile& file, std::int64_t steps_without_protocol,
                     const std::filesystem::path& cache_dir);

/// The scene with its grains and walls placed as in `world`, at rest (the memory of contacts is
/// not part of a SceneDef): a start from which variants of the model (dt, integrator, effects)
/// can be run.
SceneDef at_state_of(const World& world, SceneDef scene);

}  // namespace ratchet::app
