// Frames written while `ratchet run` steps (issue 5 §3): the scene's [output] frames_every and
// frames_per_cycle say when, frames_size, frames_layers and frames_fill what. The simulation thread
// only snapshots the World into a Frame (sim/frame.h, with the Experiment's HUD and references)
// and pushes it into render::Sequence's bounded queue; drawing and PNG encoding run on the
// Sequence's threads. Nothing here writes to the World or the Experiment: a run with frames steps
// through the same states as one without.
//
// Numbering and resume. Frames are numbered in push order, RUN_DIR/frames/frame_%06d.png, and each
// push appends a row to frames.csv (step, frame number, HUD readings). frames.csv is one of the
// run's growing CSVs: published at each checkpoint and cut at the checkpoint's step on --resume.
// Before a checkpoint is taken the Sequence is drained (wait()), so every frame frames.csv lists at
// a checkpoint is on disk. A resumed run therefore numbers on from the rows frames.csv keeps, after
// removing the frames numbered beyond them (those of steps after the checkpoint, redone): the same
// files as a run that never stopped, without gaps or duplicates. Each file is written to a
// temporary name and renamed (render::write_file_atomic), so a killed run leaves no torn PNG.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "commands/experiment.h"
#include "ratchet/render/sequence.h"
#include "ratchet/sim/world/world.h"
#include "scene/scene_file.h"

namespace ratchet::app {

/// Column lines (with unit comments) of frames.csv.
extern const char* const kFramesHeader;

class RunFrames {
 public:
  /// The frame directory of a run directory.
  static std::filesystem::path directory(const std::filesystem::path& run_dir) { return run_dir / "frames"; }
  /// Removes frame_%06d.png files numbered ≥ `first` (and temporaries of killed writes) from `dir`.
  static void remove_from(const std::filesystem::path& dir, int first);

  /// Starts the Sequence (its threads) into directory(run_dir); the first frame pushed is number
  /// `first_index`. Throws render::RenderError if the directory cannot be made.
  ///
  /// The view: the bounds of the run's first frame (`camera`, read back from frames.csv's first row
  /// on --resume; else taken from the first frame pushed), widened for a frame whose grains or walls
  /// reach beyond them. Fitted to each frame, the view zoomed in with walls compressing the sample,
  /// hiding what they did; a run cannot know its later frames (`ratchet render` takes the union of
  /// them all).
  RunFrames(const OutputDef& output, const World& world, const std::filesystem::path& run_dir,
            int first_index, std::optional<std::array<double, 4>> camera = std::nullopt);
  /// The view frames.csv's rows (data rows only, as kept on --resume) say the run's frames have:
  /// the first row's bounds; nullopt without a row, or from a frames.csv without those columns.
  static std::optional<std::array<double, 4>> camera_of(const std::string& rows);

  /// frames_per_cycle: whether the state after this step is one of the cycle's frames. Asked before
  /// the Experiment's after_step, so that a cycle-end frame reads the cycle that ended (stage, cycle
  /// N, t/t0 = 2N and ξ at the cycle's start for the ratchet arrows) before the protocol moves on.
  bool due_in_cycle(const World& world, const Experiment* exp) const;
  /// After the Experiment's events: a multiple of frames_every, or (frames_per_cycle) the start of
  /// a cycling stage.
  bool due(const World& world, const Experiment* exp) const;
  /// Snapshots the current state, pushes it (blocks while the queue is full) and appends its
  /// frames.csv row to `rows`.
  void push(const World& world, const Experiment* exp, std::string& rows);
  /// Every frame pushed is on disk (before a checkpoint); rethrows the Sequence's first error.
  void wait() { sequence_->wait(); }
  void finish() { sequence_->finish(); }
  int next_index() const { return next_index_; }
  render::SequenceStats stats() const { return sequence_->stats(); }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  const OutputDef* output_;
  std::optional<std::array<double, 4>> camera_;
  std::shared_ptr<const std::vector<ConvexPolygon>> shapes_;
  std::unique_ptr<render::Sequence> sequence_;
  int next_index_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace ratchet::app
