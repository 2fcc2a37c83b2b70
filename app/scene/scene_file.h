// Scene files (TOML, toml++): parsed and validated into a sim::SceneDef plus what the run command
// needs (how long, which outputs). Every error is one line "file:line:column: what was expected",
// thrown as SceneError (exit code 2 in main).
//
// The format is documented in README.md (Scene files); every key is listed there with its unit.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "commands/commands.h"
#include "ratchet/sim/protocol/protocol.h"
#include "ratchet/sim/world/scene_def.h"
#include "scene/frame_names.h"

namespace ratchet::app {

/// A scene file that cannot be used: the message is "file:line:column: what was expected".
struct SceneError : UsageError {
  using UsageError::UsageError;
};

/// What the run writes, at a cadence in steps (0 = not written). Measurements are computed only
/// for the outputs that ask for them.
struct OutputDef {
  std::int64_t states_every = 0;    ///< states.csv: every grain and wall state
  std::int64_t contacts_every = 0;  ///< contacts.csv: every active contact
  std::int64_t series_every = 0;    ///< series.csv: stresses, strain, Φ, Z, n_s (needs [protocol])
  bool cycles = false;              ///< cycles.csv: one row per cycle at the unloaded state
  bool cycle_contacts = false;      ///< cycle_contacts.csv: every contact at each cycle's end
  /// tracked.csv: contacts followed through the cycles, by pair (i < j) ...
  std::vector<std::pair<int, int>> track;
  int track_auto = 0;                 ///< ... and/or the k that slid most in the first cycles
  int track_select_cycles = 1;        ///< cycles the automatic choice looks at
  int track_samples_per_cycle = 200;  ///< rows per tracked contact per cycle

  // Frames: PNGs written while the run steps, RUN_DIR/frames/frame_%06d.png numbered in order, and
  // RUN_DIR/frames.csv, one row per frame (its step, number and HUD readings).
  std::int64_t frames_every = 0;  ///< a frame at each step that is a multiple (unit: steps; 0 = none)
  /// While cycling, n frames per load cycle at in-cycle steps ceil(k · 2t0/dt / n), k = 0 … n − 1
  /// (each cycle's start is k = 0), and one at the end of the last cycle (unit: frames per cycle;
  /// 0 = none; needs a [protocol] with a "cycle" stage, n ≤ 2t0/dt).
  int frames_per_cycle = 0;
  int frames_width = 1280, frames_height = 960;  ///< frames_size (unit: px), 320 / 240 … 8192
  std::vector<std::string> frames_layers = default_frame_layers();  ///< names of scene/frame_names.h
  std::string frames_fill = "none";                                 ///< a name of kGrainFillNames
  bool frames() const { return frames_every > 0 || frames_per_cycle > 0; }
};

/// What the measurements need.
struct MeasureDef {
  double strain_radius = 10.0;  ///< the strain set: centroids within this of the centre (unit: ℓ)
  int min_contacts = 2;         ///< ... with at least this many grain–grain contacts (no rattlers)
};

/// A loaded scene: the model for sim, and the run's length and outputs for app.
struct SceneFile {
  std::string path;  ///< as given (used in messages)
  std::string text;  ///< the file's text, recorded in run.json as the scene as run
  SceneDef scene;
  std::int64_t seed = -1;  ///< [grains.voronoi] seed; −1 for explicit grains
  std::int64_t steps = 0;  ///< without a protocol: run.steps, or ceil(run.duration / dt); 0 with one
  std::optional<ProtocolDef> protocol;  ///< the experiment's stages ([protocol])
  int checkpoint_cycles = 1;            ///< run.checkpoint_cycles: a checkpoint every this many cycles
  OutputDef output;
  MeasureDef measure;
  /// "file:line:column: " of each grain's entry ([[grains.polygon]], or [grains.voronoi] for all).
  std::vector<std::string> grain_at;
  /// The message with the location of the first grain it names ("grain N"), or "path: " before it.
  std::string locate(const std::string& message) const;
};

/// Changes to a scene, for sweeps: the Voronoi seed, and the cycling stages' amplitude, t0, cycles.
struct SceneVariant {
  std::optional<std::int64_t> seed;
  std::optional<double> amplitude, t0;
  std::optional<std::int64_t> cycles;
};
/// The scene text with the variant applied (as TOML written by toml++: comments are not kept, a
/// first comment line says where it came from). Throws SceneError if the scene has no Voronoi
/// grains (for a seed) or no cycling stage (for the others), or if the result does not load.
std::string scene_variant(std::string_view text, const std::string& path, const SceneVariant& v);

/// Parses scene text; `path` is only used in messages. Throws SceneError.
SceneFile parse_scene(std::string_view text, const std::string& path);
/// Reads and parses a scene file. Throws SceneError (also for a file that cannot be read).
SceneFile load_scene_file(const std::string& path);
/// The load cycles of all the protocol's cycling stages.
int cycle_count(const ProtocolDef& protocol);
/// The text of a scene file; throws SceneError for a missing or unreadable file, a directory, a
/// device or pipe, or more than 256 MiB.
std::string read_scene_text(const std::string& path);

}  // namespace ratchet::app
