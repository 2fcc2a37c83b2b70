// What `ratchet serve` shows: a live simulation of a scene (stepped with its protocol, when it has
// one) or a finished run read back from its directory (one frame per recorded cycle end).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands/experiment.h"
#include "ratchet/sim/frame.h"
#include "ratchet/sim/world/world.h"
#include "rundir/run_dir.h"
#include "scene/scene_file.h"

namespace ratchet::app::serve {

/// One sample of a contact's history (units: t in t_s, forces in k_n ℓ, ξ in ℓ).
struct ContactSample {
  double t = 0.0, fn = 0.0, ft = 0.0, xi = 0.0;
  bool sliding = false;
};

/// A contact as the inspector names it: grains i and j, or grain i and wall side w (j = −1 − w).
struct ContactKey {
  int i = -1, j = -1;
  friend bool operator==(ContactKey, ContactKey) = default;
};
/// "12–40" or "12–bottom wall".
std::string describe(ContactKey key);

/// A scene stepped live. Not thread-safe: the inspector thread alone uses it.
class LiveSim {
 public:
  /// Loads and builds the scene and its protocol. Throws UsageError (exit 2) on a bad scene.
  LiveSim(const std::string& scene_path, int threads);

  const SceneFile& file() const { return *file_; }
  const World& world() const { return world_; }
  /// One step with the protocol's loads. False (and nothing done) once the run has ended.
  bool step();
  /// Up to `steps` steps as step() takes them, in one World::advance (so that with several
  /// threads the team stays together across them), calling `after_each` after every step on this
  /// thread; it stops when that returns false or the run ends. Returns the steps taken.
  std::int64_t advance(std::int64_t steps, const std::function<bool()>& after_each);
  /// Why the run ended (the protocol is done, the scene's steps are done, a failure); "" running.
  const std::string& ended() const { return ended_; }
  /// A Frame of the current state, with the experiment's references (displacement since the
  /// start of cycling, ξ at the last cycle's start, the strain set, the HUD).
  Frame frame() const;
  /// The current state of a contact; nullopt when the two are not touching.
  std::optional<ContactSample> contact(ContactKey key) const;
  /// Steps between two samples of the selected contact's history: ~1000 a cycle while cycling.
  std::int64_t history_interval() const;
  std::string stage() const;
  int cycle() const;
  double mu() const;

 private:
  std::unique_ptr<SceneFile> file_;  // the Experiment keeps a pointer to it
  World world_;
  std::optional<Experiment> exp_;
  ExperimentRows rows_;  // the experiment's table rows: not written anywhere here
  std::shared_ptr<const std::vector<ConvexPolygon>> shapes_;
  std::string ended_;

  void after_step();  // the protocol's events after a step, and whether the run has ended
};

/// A finished run: its recorded cycle ends. Not thread-safe.
class Replay {
 public:
  /// Opens the run directory. Throws UsageError (exit 2) when it has no recorded cycles.
  explicit Replay(const std::string& dir);
  const RunDir& run() const { return run_; }
  const std::vector<int>& cycles() const { return cycles_; }
  /// The frame at the end of cycles()[index] (the last one asked for is cached).
  const Frame& frame(int index);
  /// The contact's recorded history: tracked.csv's samples when the run tracked it, otherwise its
  /// state at each cycle end (cycle_contacts.csv). Empty when it was never recorded.
  std::vector<ContactSample> history(ContactKey key) const;
  double mu() const;

 private:
  RunDir run_;
  std::vector<int> cycles_;
  int cached_ = -1;
  Frame frame_;
};

}  // namespace ratchet::app::serve
