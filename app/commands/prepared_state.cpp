// The benchmarks' prepared sample (commands/prepared_state.h).
#include "commands/prepared_state.h"

#include <chrono>
#include <cstdio>
#include <span>
#include <stdexcept>

#include "commands/state_check.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "ratchet/sim/protocol/protocol.h"

namespace ratchet::app {

namespace {
World create_or_throw(const SceneDef& s) {
  Result<World> w = World::create(s);
  if (!w) throw std::runtime_error("prepare: " + w.error());
  return std::move(w).value();
}

// A cached state is reused only if this build steps it as the build that cached it did (its key
// holds state_check_line), and if it was prepared from this scene file's text (a changed
// [protocol] or step count prepares again; the state's own scene hash covers the grains, walls
// and effects). Before, a state cached by an older build was taken as it was: two builds compared
// in turn then ran on different samples.
std::string cache_key(const SceneFile& file, std::int64_t steps_without_protocol,
                      std::span<const std::uint8_t> state) {
  return "scene file " + io::text::hex(io::text::fnv1a(file.text)) + "\npreparation " +
         (file.protocol ? std::string("stages") : std::to_string(steps_without_protocol) + " steps") + "\n" +
         state_check_line(file.scene, state);
}

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}
}  // namespace

World prepared_state(const SceneFile& file, std::int64_t steps_without_protocol,
                     const std::filesystem::path& cache_dir) {
  // One cache per kind of preparation: a protocol's stages, or a step count.
  const std::string name = file.protocol
                               ? "prepared-stages.bin"
                               : "prepared-" + std::to_string(steps_without_protocol) + "-steps.bin";
  const std::filesystem::path cache = cache_dir / name;
  std::filesystem::path key_file = cache;
  key_file.replace_extension(".key");
  World w = create_or_throw(file.scene);
  std::error_code ec;
  if (std::filesystem::exists(cache, ec)) {
    const std::string bytes = io::read_file(cache);
    if (w.restore_state(as_bytes(bytes)).ok()) {  // the scene hash checked
      if (std::filesystem::exists(key_file, ec) &&
          io::read_file(key_file) == cache_key(file, steps_without_protocol, as_bytes(bytes)))
        return w;
      std::printf("the cached state in %s was not written by this build from this scene file\n",
                  cache.c_str());
    }
    w = create_or_throw(file.scene);
  }
  w.set_threads(2);
  const auto t0 = std::chrono::steady_clock::now();
  if (file.protocol) {
    std::printf("preparing the compressed state: the stages of %s before cycling (cached in %s) ...\n",
                file.path.c_str(), cache.c_str());
    std::fflush(stdout);
    Result<Protocol> made = Protocol::create(*file.protocol, file.scene);
    if (!made) throw std::runtime_error("prepare: " + made.error());
    Protocol protocol = std::move(made).value();
    while (!protocol.done() && protocol.stage().kind != StageKind::kCycle) {
      protocol.prepare(w);
      if (!w.step()) throw std::runtime_error("prepare: " + w.failure()->message);
      if (protocol.after_step(w).failed) throw std::runtime_error("prepare: " + protocol.failure());
    }
    protocol.prepare(w);  // the loads of the start of cycling
  } else {
    std::printf("preparing the compressed state: %lld steps of %s (cached in %s) ...\n",
                static_cast<long long>(steps_without_protocol), file.path.c_str(), cache.c_str());
    std::fflush(stdout);
    if (!w.advance(steps_without_protocol)) throw std::runtime_error("prepare: " + w.failure()->message);
  }
  std::printf("  prepared in %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  io::ensure_directory(cache_dir);
  const std::vector<std::uint8_t> bytes = w.save_state();
  io::write_atomic(cache, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  io::write_atomic(key_file, cache_key(file, steps_without_protocol, bytes));  // after the state
  return w;
}

SceneDef at_state_of(const World& w, SceneDef s) {
  for (int i = 0; i < w.grain_count(); ++i) {
    s.grains[static_cast<std::size_t>(i)].position = w.position(i);
    s.grains[static_cast<std::size_t>(i)].angle = w.angle(i);
    s.grains[static_cast<std::size_t>(i)].velocity = Vec2::Zero();
    s.grains[static_cast<std::size_t>(i)].omega = 0.0;
  }
  for (int k = 0; k < kWallCount; ++k)
    if (s.walls[static_cast<std::size_t>(k)])
      s.walls[static_cast<std::size_t>(k)]->position = w.wall(static_cast<WallSide>(k)).position;
  s.gravity = w.gravity();  // as the preparation left it (off after compression)
  return s;
}

}  // namespace ratchet::app
