// Scene files (TOML, toml++): parsed and validated into a sim::SceneDef plus what the run command
// needs (how long, which outputs). Every error is one line "file:line:column: what was expected",
// thrown as SceneError (exit code 2 in main).
//
// The format is documented in README.md (Scene files); every key is listed there with its unit.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "commands/commands.h"
#include "ratchet/sim/world/scene_def.h"

namespace ratchet::app {

/// A scene file that cannot be used: the message is "file:line:column: what was expected".
struct SceneError : UsageError {
  using UsageError::UsageError;
};

/// What the run writes, at a cadence in steps (0 = not written).
struct OutputDef {
  std::int64_t states_every = 0;    ///< states.csv: every grain and wall state
  std::int64_t contacts_every = 0;  ///< contacts.csv: every active contact
};

/// A loaded scene: the model for sim, and the run's length and outputs for app.
struct SceneFile {
  std::string path;   ///< as given (used in messages)
  std::string text;   ///< the file's text, recorded in run.json as the scene as run
  SceneDef scene;
  std::int64_t steps = 0;  ///< how many steps to run: run.steps, or ceil(run.duration / dt)
  OutputDef output;
};

/// Parses scene text; `path` is only used in messages. Throws SceneError.
SceneFile parse_scene(std::string_view text, const std::string& path);
/// Reads and parses a scene file. Throws SceneError (also for a file that cannot be read).
SceneFile load_scene_file(const std::string& path);

}  // namespace ratchet::app
