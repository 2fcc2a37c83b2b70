// The experiment's measurements and tables for `ratchet run` (issue 4): what a scene with a
// [protocol] records on top of the World's own states and contacts.
//
//   series.csv          every series_every steps: t, stage, cycle, σ1, σ2, p, q, measured wall
//                       stresses, box, γ, ε_v, Φ, Z, n_s, kinetic energy
//   cycles.csv          one row per cycle at the unloaded state (N = 0 at the start of cycling):
//                       γ_N, Φ_N, Δγ_N, n_s, Z, and n_s averaged over the cycle
//   cycle_contacts.csv  every contact at each cycle's end, with ξ and its change over the cycle
//   cycle_grains.csv    every grain's placement at each cycle's end (with cycle_contacts: a frame)
//   tracked.csv         tracked contacts (by pair, or the k that slid most in the first cycles)
//                       sampled ≥ 100 times a cycle: f_n, f_t, ξ_e, ξ_total, ξ, sliding
//
// Every row starts with the World step, so a resumed run can cut each table at its checkpoint's
// step. Measurements are computed only when one of these tables asks for them.
//
// State that outlives a step (the strain set's reference, ξ at the last cycle's end, γ_{N−1}, the
// tracked contacts) is saved with the World and the Protocol in a run checkpoint. The automatic
// choice of tracked contacts buffers samples of every contact during its first cycles and writes
// the chosen ones at the end of them: no checkpoint is taken inside that window
// (can_checkpoint()), so a resumed run repeats it from the stage's start.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "ratchet/sim/frame.h"
#include "ratchet/sim/measure/strain.h"
#include "ratchet/sim/protocol/protocol.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

/// The experiment's table rows produced by one step (appended to the run's files).
struct ExperimentRows {
  std::string series, cycles, cycle_contacts, tracked, cycle_grains;
  void clear() {
    series.clear(), cycles.clear(), cycle_contacts.clear(), tracked.clear(), cycle_grains.clear();
  }
};

/// Column lines (with unit comments) of the experiment's tables.
extern const char* const kSeriesHeader;
extern const char* const kCyclesHeader;
extern const char* const kCycleContactsHeader;
extern const char* const kTrackedHeader;
extern const char* const kCycleGrainsHeader;

class Experiment {
 public:
  Experiment(const SceneFile& file, Protocol protocol);

  Protocol& protocol() { return protocol_; }
  const Protocol& protocol() const { return protocol_; }

  /// Rows of the run's first state (step 0, or the step a run starts from).
  void start(const World& world, ExperimentRows& out);
  /// After each step: the protocol's events and this step's rows. Returns the events.
  /// After each step; takes the World's ended contacts (World::record_ended_contacts must be on
  /// from the first step, so that a resumed run sees what a run never stopped sees).
  ProtocolEvents after_step(World& world, ExperimentRows& out);

  /// False inside the automatic tracking's selection window (its samples are in memory only).
  bool can_checkpoint() const;
  /// The stage that ended last ("" none): run checkpoints of stage ends carry it.
  const std::string& last_completed_stage() const { return last_completed_; }

  // [SECTION] readings (progress line, frames, summary)
  bool cycling() const;
  int cycle() const { return cycle_; }  ///< cycles completed in the cycling stage
  double last_gamma() const { return last_gamma_; }
  double last_phi() const { return last_phi_; }
  const std::vector<std::pair<int, int>>& tracked() const { return tracked_; }
  /// Grains of the strain set (0 before cycling) and the rattlers left out of it.
  int strain_set_size() const { return gauge_ ? static_cast<int>(gauge_->ids().size()) : 0; }
  /// The grains of the strain set (empty before it is chosen).
  std::vector<int> strain_ids() const { return gauge_ ? gauge_->ids() : std::vector<int>{}; }
  int rattlers() const { return rattlers_; }
  /// The head-up display and references for a Frame of the current state.
  FrameHud hud(const World& world) const;
  /// Valid while this Experiment lives and does not step.
  FrameReference frame_reference(const World& world) const;

  // [SECTION] state
  std::vector<std::uint8_t> save() const;
  /// Restores save()'d bytes; `world` is already restored (the strain gauge is rebuilt from the
  /// saved reference positions). Fails with one line.
  Result<bool> restore(std::span<const std::uint8_t> bytes, const World& world);
  /// Starts this run's protocol after stage `name` of a checkpoint from another run: keeps the
  /// measurement state, moves the protocol to the stage after `name` at the World's step.
  Result<bool> continue_after(const std::string& name, const World& world);

 private:
  struct Sample {
    std::int64_t step;
    double t, t_over_t0, sigma1, fn, ft, xi_elastic, xi_total;
    bool sliding;
    int cycle;            ///< the cycle it was taken in (choose_tracked may run after the stage has ended)
    bool formed = false;  ///< the contact's memory started again since its sample before
  };
  void begin_cycling(const World& world, ExperimentRows& out);
  void cycle_end(const World& world, int n, ExperimentRows& out);
  void sample_tracked(const World& world, ExperimentRows& out);
  void choose_tracked(ExperimentRows& out);
  void contacts_ended(const std::vector<std::uint64_t>& keys);
  void series_row(const World& world, ExperimentRows& out);
  std::vector<Vec2> positions(const World& world) const;
  std::vector<std::pair<std::uint64_t, double>> xi_by_key(const World& world) const;
  std::int64_t track_interval() const;
  void append_sample(std::uint64_t key, const Sample& s, int cycle, std::string& out) const;

  const SceneFile* file_;
  Protocol protocol_;
  bool want_strain_ = false, want_packing_ = false;

  // Measurement state (saved).
  bool has_reference_ = false;
  std::vector<Vec2> reference_;  ///< centroids at the start of cycling
  std::vector<double> reference_angle_;
  std::optional<StrainGauge> gauge_;
  int cycle_ = 0;  ///< cycles completed
  double last_gamma_ = std::numeric_limits<double>::quiet_NaN();
  double last_phi_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<std::uint64_t, double>> xi_cycle_start_;  ///< sorted by key
  std::vector<std::pair<int, int>> tracked_;                      ///< chosen (explicit, then automatic)
  bool tracked_chosen_ = false;
  std::string last_completed_;
  int rattlers_ = 0;  ///< left out of the strain set at the start of cycling (not saved: reporting only)

  // Per cycle (not saved: checkpoints are taken at cycle ends only while cycling).
  double ns_sum_ = 0.0;
  int ns_count_ = 0;
  // The selection window's samples of every contact (not saved, see can_checkpoint()).
  std::map<std::uint64_t, std::vector<Sample>> window_;
  std::map<std::uint64_t, double> slip_score_;
  std::map<std::uint64_t, double> last_xi_;
  /// Contacts whose memory started again since their last sample (all while the choice of tracked
  /// contacts is open, the tracked ones after): their next sample is `formed`.
  std::set<std::uint64_t> reformed_;
};

}  // namespace ratchet::app
