// The inspector thread of `ratchet serve`: the only thread that steps the simulation and the only
// one that calls ImGui and OpenGL. A frame is two canvases side by side, the simulation frame
// (render::draw_frame, with the selection highlighted) on the left and the ImGui control panel
// (render::ui) on the right, published as two JPEG parts, each only when it changed (a press on a
// button sends the small panel alone). Input comes from the Exchange's queue.
//
// [SECTION] index
//   InspectorOptions  canvas sizes, JPEG quality, pacing
//   Inspector         run(): input → stepping → drawing → publishing, until the Exchange stops
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "ratchet/render/canvas.h"
#include "ratchet/render/layers.h"
#include "ratchet/render/plot.h"
#include "ratchet/render/ui.h"
#include "serve/exchange.h"
#include "serve/source.h"

namespace ratchet::app::serve {

struct InspectorOptions {
  int frame_width = 920;  ///< the simulation frame (unit: px)
  int panel_width = 400;  ///< the control panel beside it (unit: px)
  int height = 760;       ///< both (unit: px)
  int jpeg_quality = 82;
  /// While playing, stepping stops after this long so a frame is drawn (unit: ms).
  int step_budget_ms = 40;
  int min_frame_ms = 33;  ///< frames at most this often while playing (~30 fps)
  /// A frame answering pointer moves redraws a stale (but unchanged) world only when it is this old
  /// (unit: ms); a frame answering a press or a release never does.
  int input_world_ms = 100;
  int replay_frame_ms = 150;            ///< replay: a new cycle at most this often while playing
  std::size_t history_capacity = 4000;  ///< samples kept of the selected contact (a ring)
};

class Inspector {
 public:
  using Source = std::variant<std::unique_ptr<LiveSim>, std::unique_ptr<Replay>>;
  /// Creates the canvases (throws render::RenderError).
  Inspector(Source source, Exchange& exchange, InspectorOptions options = {});
  ~Inspector();

  /// Runs until exchange.stop(). Throws on a renderer or encoder failure.
  void run();

 private:
  using Clock = std::chrono::steady_clock;
  struct Selection {
    enum class Kind { kNone, kGrain, kContact };
    Kind kind = Kind::kNone;
    int grain = -1;
    ContactKey contact;
  };
  struct Pointer {
    double x = -1e30, y = -1e30;
    bool down = false;
    double wheel = 0.0;
  };

  bool live() const { return std::holds_alternative<std::unique_ptr<LiveSim>>(source_); }
  LiveSim& sim() { return *std::get<std::unique_ptr<LiveSim>>(source_); }
  Replay& replay() { return *std::get<std::unique_ptr<Replay>>(source_); }
  bool ended() const;

  bool consume_inputs();
  void advance();
  bool frame_due() const;
  std::chrono::milliseconds idle_wait() const;
  void step_once();
  void after_step();  // a step's bookkeeping: the picture is stale, the rate, the history
  void draw_and_publish(bool input);
  void render_world();
  void render_panel(double dt);
  bool apply_controls();
  void pick(double x, double y);
  void select(Selection s);
  void record_history();
  void update_panel_text();
  void rebuild_plots();
  std::string state_json(std::uint64_t seq) const;
  std::string contacts_json() const;

  Source source_;
  Exchange& ex_;
  InspectorOptions o_;
  render::Canvas frame_canvas_, panel_canvas_;
  render::ui::InspectorControls controls_, before_;
  render::Image frame_image_, panel_image_;
  render::Image sent_panel_;  // the panel as last sent
  Frame frame_;
  render::FrameLayout layout_;
  bool has_layout_ = false;
  bool world_stale_ = true;    // the simulation moved on since frame_ was taken
  bool world_dirty_ = true;    // frame_image_ must be redrawn (layers, selection, cycle changed)
  bool world_unsent_ = false;  // frame_image_ was drawn since the world was last sent
  bool settle_frame_ = false;  // one more frame after an input (for ImGui's popups)
  Clock::time_point world_drawn_at_{}, published_at_{}, last_replay_advance_{};
  Clock::time_point panel_drawn_at_ = Clock::now();
  std::int64_t steps_left_ = 0;
  std::deque<InputEvent> pending_;
  Pointer pointer_;
  bool button_ = false;  // the last input consumed was a press or a release
  std::uint64_t last_input_id_ = 0, published_input_id_ = 0;
  Clock::time_point last_input_received_{};
  double input_ms_ = 0.0;  // the last input's arrival → its frame published (unit: ms)
  Selection selection_;
  std::deque<ContactSample> history_;
  bool history_changed_ = true;
  render::Plot force_loop_, xi_plot_;
  // Rates for the status lines.
  Clock::time_point rate_since_ = Clock::now();
  std::int64_t rate_steps_ = 0, rate_frames_ = 0;
  // Updated once a second, like the rates: a panel that only shows them again is not sent again.
  double steps_per_s_ = 0.0, frames_per_s_ = 0.0, shown_frame_ms_ = 0.0;
  double draw_ms_ = 0.0;                                      // the last published frame, all of it
  double world_ms_ = 0.0, panel_ms_ = 0.0, encode_ms_ = 0.0;  // its parts (the last of each)
};

}  // namespace ratchet::app::serve
