// commands/state_check.h.
#include "commands/state_check.h"

#include "io/text.h"
#include "ratchet/sim/world/world.h"

namespace ratchet::app {

namespace {
// Enough for every contact of a compressed sample to be stepped through its law (the step's
// arithmetic, the neighbour list and the contact memory), cheap beside any preparation.
constexpr std::int64_t kCheckSteps = 20;

std::uint64_t check_hash(const SceneDef& scene, std::span<const std::uint8_t> state) {
  Result<World> made = World::create(scene);
  if (!made) return 0;
  World w = std::move(made).value();
  if (!w.restore_state(state).ok()) return 0;
  w.set_threads(1);
  if (!w.advance(kCheckSteps)) return 0;
  return w.state_hash();
}
}  // namespace

std::string state_check_line(const SceneDef& scene, std::span<const std::uint8_t> state) {
  return "after " + std::to_string(kCheckSteps) + " steps " + io::text::hex(check_hash(scene, state)) + "\n";
}

}  // namespace ratchet::app
