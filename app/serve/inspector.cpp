// The inspector thread (serve/inspector.h).
//
// [SECTION] index
//   loop        run(): take input, step within a time budget, draw when due, publish
//   input       one button transition per frame (Dear ImGui 1.86 reads io.MouseDown per frame)
//   drawing     the world canvas, the panel canvas, the controls' effects, a JPEG for each that changed
//   selection   picking a grain or a contact in the frame, the selected contact's history
//   state       /state and /contacts as JSON
#include "serve/inspector.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/text.h"
#include "serve/jpeg.h"

namespace ratchet::app::serve {

using namespace io::text;
using std::chrono::duration;
using std::chrono::milliseconds;

namespace {
// Input events taken from the exchange and not yet applied, at most (about a second of a pointer's
// moves; the exchange holds as many more).
constexpr std::size_t kMaxPendingInputs = 256;

double ms_since(std::chrono::steady_clock::time_point t) {
  return duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

render::Layers initial_layers() {
  return render::Layers{};  // the renderer's defaults: every layer but the ratchet arrows
}

bool same_layers(const render::Layers& a, const render::Layers& b) {
  return a.grains == b.grains && a.fill == b.fill && a.colour_bar == b.colour_bar && a.walls == b.walls &&
         a.forces == b.forces && a.sliding == b.sliding && a.ratchet == b.ratchet &&
         a.strain_set == b.strain_set && a.hud == b.hud && a.scale_bar == b.scale_bar;
}
}  // namespace

Inspector::Inspector(Source source, Exchange& exchange, InspectorOptions options)
    : source_(std::move(source)),
      ex_(exchange),
      o_(options),
      frame_canvas_(o_.frame_width, o_.height),
      panel_canvas_(o_.panel_width, o_.height) {
  controls_.layers = initial_layers();
  if (live()) {
    controls_.title = sim().file().scene.name + " — live simulation";
    controls_.speed = 20;
    controls_.speed_max = 5000;
  } else {
    controls_.title =
        replay().run().scene().scene.name + (replay().run().status() == "running"
                                                 ? " — recorded run, unfinished (to its last checkpoint)"
                                                 : " — recorded run");
    controls_.cycle_count = static_cast<int>(replay().cycles().size());
    controls_.cycle_index = controls_.cycle_count - 1;
    controls_.speed = 1;
    controls_.speed_max = std::max(2, controls_.cycle_count);
  }
  before_ = controls_;
}

Inspector::~Inspector() = default;

bool Inspector::ended() const {
  if (std::holds_alternative<std::unique_ptr<LiveSim>>(source_))
    return !std::get<std::unique_ptr<LiveSim>>(source_)->ended().empty();
  return false;
}

// [SECTION] loop

void Inspector::run() {
  draw_and_publish(false);
  while (!ex_.stopping()) {
    // Taken from the exchange only while few wait here: a flood then fills the exchange's bounded
    // queue, whose POSTs get 503, instead of a backlog here that took minutes to catch up.
    if (pending_.size() < kMaxPendingInputs)
      for (const InputEvent& e : ex_.take_inputs()) pending_.push_back(e);
    const bool input = consume_inputs();
    if (!input) advance();
    // Input arrived while stepping: it goes first, before any frame that is due (a frame drawn
    // now would make it wait a whole frame more).
    if (!input && ex_.has_input()) continue;
    if (input || frame_due()) {
      // Nobody watching: keep stepping, keep /state fresh, draw nothing.
      if (input || ex_.seconds_since_frame_request() < 3.0) {
        draw_and_publish(input);
      } else {
        ex_.set_state(state_json(ex_.frame_seq()));
        published_at_ = Clock::now();
        steps_left_ = controls_.speed;
        settle_frame_ = false;
        if (!(controls_.playing && live())) ex_.wait_input(milliseconds(100));
      }
      continue;
    }
    ex_.wait_input(idle_wait());
  }
}

void Inspector::advance() {
  if (!controls_.playing) return;
  if (!live()) {
    if (ms_since(last_replay_advance_) < o_.replay_frame_ms) return;
    last_replay_advance_ = Clock::now();
    const int last = controls_.cycle_count - 1;
    controls_.cycle_index = std::min(last, controls_.cycle_index + controls_.speed);
    if (controls_.cycle_index >= last) controls_.playing = false;
    before_.cycle_index = controls_.cycle_index, before_.playing = controls_.playing;
    world_dirty_ = history_changed_ = true;
    return;
  }
  if (ended()) {
    controls_.playing = before_.playing = false;
    world_dirty_ = true;
    return;
  }
  // Step until the frame's steps are done, the time budget is spent, or input arrives: a frame
  // never waits for a whole speed batch.
  // The steps in one LiveSim::advance (with several threads the team stays together across
  // them); after each, the work step_once does and the same tests.
  const Clock::time_point start = Clock::now();
  if (steps_left_ > 0 && !ended() && !ex_.has_input() && ms_since(start) < o_.step_budget_ms) {
    std::int64_t called = 0;
    const std::int64_t taken = sim().advance(steps_left_, [&] {
      ++called;
      after_step();
      --steps_left_;
      return steps_left_ > 0 && !ex_.has_input() && ms_since(start) < o_.step_budget_ms;
    });
    if (taken > called) after_step(), --steps_left_;  // a failed step: the world changed too
  }
  if (ended()) controls_.playing = before_.playing = false;
}

bool Inspector::frame_due() const {
  if (world_dirty_ || settle_frame_) return true;
  // A world drawn and held back for input is sent by the frame that follows the input's
  // (settle_frame_); when paused, at the latest now.
  if (world_unsent_ && !(controls_.playing && live())) return true;
  // A frame answering input may have left the picture of a stepped world behind: once stepping
  // stops (paused, a single step) it is drawn.
  if (world_stale_ && !(controls_.playing && live())) return true;
  if (!controls_.playing || !live()) return false;
  const double since = ms_since(published_at_);
  return (steps_left_ == 0 && since >= o_.min_frame_ms) || since >= o_.step_budget_ms + 10;
}

milliseconds Inspector::idle_wait() const {
  if (controls_.playing)
    return milliseconds(std::max(1, static_cast<int>(o_.min_frame_ms - ms_since(published_at_))));
  return milliseconds(250);
}

void Inspector::step_once() {
  if (!live()) return;
  if (!sim().step()) return;
  after_step();
}

void Inspector::after_step() {
  world_stale_ = true;
  ++rate_steps_;
  if (selection_.kind == Selection::Kind::kContact &&
      sim().world().step_count() % sim().history_interval() == 0)
    record_history();
}

// [SECTION] input

// The queued events up to and including the first button or wheel event: a press and its
// release always land in different frames. Returns whether anything was consumed.
bool Inspector::consume_inputs() {
  bool any = false;
  while (!pending_.empty()) {
    const InputEvent e = pending_.front();
    pending_.pop_front();
    any = true;
    button_ = false;
    last_input_id_ = e.id;
    last_input_received_ = e.received;
    if (e.kind == InputEvent::Kind::kLeave) {
      pointer_.x = pointer_.y = -1e30;
      continue;
    }
    pointer_.x = e.x, pointer_.y = e.y;
    if (e.kind == InputEvent::Kind::kMove) continue;
    if (e.kind == InputEvent::Kind::kWheel) {
      pointer_.wheel += e.wheel;
      break;
    }
    const bool down = e.kind == InputEvent::Kind::kDown;
    if (down == pointer_.down) continue;  // a repeated press or a stray release
    pointer_.down = down;
    button_ = true;
    if (down && e.x < o_.frame_width) pick(e.x, e.y);
    break;
  }
  return any;
}

// [SECTION] drawing

void Inspector::draw_and_publish(bool input) {
  const Clock::time_point start = Clock::now();
  // The panel first: its widgets act on this frame's input (a checkbox draws its new state at
  // once; a button's label follows in the next frame, see settle_frame_), then the world with
  // what they changed.
  const double dt = std::max(1e-3, duration<double>(Clock::now() - panel_drawn_at_).count());
  render_panel(dt);
  apply_controls();
  // A frame answers the pointer (input, or the frame that follows it, settle_frame_, for ImGui's
  // popups): the world is redrawn only when the input changed it (a layer, a selection), so a
  // press over the panel costs the panel alone, not the 400-grain frame; a world that merely moved
  // on waits for the next frame that does not answer input, or, while the pointer keeps moving
  // (no button), until its picture is older than input_world_ms.
  const bool answering = input || settle_frame_;
  const bool world_changed = world_dirty_ || !has_layout_;
  const bool world_due =
      world_changed ||
      (world_stale_ && (!answering || (!button_ && ms_since(world_drawn_at_) >= o_.input_world_ms)));
  // More input already waiting (the release after a press) when this input changed the world (a
  // pick): ImGui has seen this frame, which is all it needs; the world is drawn and sent for the
  // last event of the burst (but at least every 50 ms, so a pointer that keeps moving does not
  // hold the picture back). A frame of the panel alone is cheap: it goes out.
  if (input && world_changed && (!pending_.empty() || ex_.has_input()) && ms_since(published_at_) < 50.0) {
    settle_frame_ = true;
    return;
  }
  // The world, when due. Input that arrived while a world that merely moved on was drawn goes
  // first: this picture goes with the next frame (sent now, the input would wait for its JPEG, and
  // the browser would decode it before the answer).
  if (world_due) {
    render_world();
    if (!answering && ex_.has_input()) return;
  }
  const int w = o_.frame_width + o_.panel_width, h = o_.height;
  std::vector<FramePart> parts;
  double encode_ms = 0.0;
  const auto add_part = [&](const char* name, int x, int width, const render::Image& image) {
    const Clock::time_point encode_start = Clock::now();
    FramePart p{name, x, 0, width, o_.height, 0, nullptr};
    p.jpeg = std::make_shared<const std::vector<std::uint8_t>>(
        encode_jpeg(image.rgba.data(), width, o_.height, o_.jpeg_quality));
    encode_ms += ms_since(encode_start);
    parts.push_back(std::move(p));
  };
  // Only a panel that looks different is sent (the pointer moving over a label changes nothing).
  if (panel_image_.rgba != sent_panel_.rgba) {
    add_part("panel", o_.frame_width, o_.panel_width, panel_image_);
    sent_panel_.rgba = panel_image_.rgba;
  }
  // A world drawn and not sent yet goes with this frame, unless this frame answers input that did
  // not change it (then it goes with the next one).
  if (world_unsent_ && (world_due || !input)) {
    add_part("world", 0, o_.frame_width, frame_image_);
    world_unsent_ = false;
  }
  if (!parts.empty()) encode_ms_ = encode_ms;
  draw_ms_ = ms_since(start);
  ++rate_frames_;
  const double since = duration<double>(Clock::now() - rate_since_).count();
  if (since >= 1.0) {
    steps_per_s_ = static_cast<double>(rate_steps_) / since,
    frames_per_s_ = static_cast<double>(rate_frames_) / since;
    shown_frame_ms_ = draw_ms_;
    rate_steps_ = rate_frames_ = 0;
    rate_since_ = Clock::now();
  }
  if (last_input_id_ != published_input_id_)
    input_ms_ = ms_since(last_input_received_), published_input_id_ = last_input_id_;
  ex_.publish(std::move(parts), last_input_id_, w, h, state_json(ex_.frame_seq() + 1), contacts_json());
  published_at_ = Clock::now();
  steps_left_ = controls_.speed;
  // ImGui places a new popup (the colour-by list) in the frame after the one that opened it: an
  // input is followed by one more frame.
  settle_frame_ = input;
}

void Inspector::render_world() {
  const Clock::time_point start = Clock::now();
  if (live()) {
    if (world_stale_ || frame_.grains.empty()) frame_ = sim().frame();
  } else {
    frame_ = replay().frame(controls_.cycle_index);
  }
  world_stale_ = world_dirty_ = false;
  const render::Layers& layers = controls_.layers;
  frame_canvas_.begin();
  render::draw_frame(frame_canvas_, frame_, layers);
  layout_ = render::frame_layout(frame_canvas_, frame_, layers);
  has_layout_ = true;
  // The selection on top: a thick outline, or a ring at the contact point and its grains outlined.
  const render::Color mark = render::Color::hex(0xCC0099);
  const auto outline = [&](int i, double width) {
    if (i < 0 || i >= static_cast<int>(frame_.grains.size())) return;
    std::vector<render::PixelPos> px;
    for (const Vec2& v : frame_.vertices(i)) px.push_back(layout_.view.to_pixel(v));
    frame_canvas_.polyline(px, mark, width, true);
  };
  frame_canvas_.push_clip(layout_.box);
  if (selection_.kind == Selection::Kind::kGrain) outline(selection_.grain, 3.0);
  if (selection_.kind == Selection::Kind::kContact) {
    outline(selection_.contact.i, 1.5);
    outline(selection_.contact.j, 1.5);
    for (const FrameContact& c : frame_.contacts)
      if (c.i == selection_.contact.i && c.j == selection_.contact.j) {
        const render::PixelPos p = layout_.view.to_pixel(c.point);
        frame_canvas_.circle(p, std::max(7.0, 0.25 * layout_.view.to_pixels(1.0)), mark, 3.0);
      }
  }
  frame_canvas_.pop_clip();
  frame_canvas_.end(frame_image_);
  world_unsent_ = true;
  world_drawn_at_ = Clock::now();
  world_ms_ = ms_since(start);
}

void Inspector::render_panel(double dt) {
  const Clock::time_point start = Clock::now();
  update_panel_text();
  if (history_changed_) rebuild_plots();
  render::Canvas::Pointer p;
  p.pos = {pointer_.x - o_.frame_width, pointer_.y};
  p.down = pointer_.down;
  p.wheel = pointer_.wheel;
  p.dt = dt;
  pointer_.wheel = 0.0;
  panel_canvas_.set_pointer(p);
  panel_canvas_.begin();
  render::ui::draw_inspector_panel(panel_canvas_, controls_);
  panel_canvas_.end(panel_image_);
  panel_drawn_at_ = Clock::now();
  panel_ms_ = ms_since(start);
}

// What the widgets changed: applied here; true when the frame must be drawn again for it.
bool Inspector::apply_controls() {
  bool changed = false;
  if (!same_layers(controls_.layers, before_.layers)) world_dirty_ = true, changed = true;
  if (controls_.cycle_index != before_.cycle_index) world_dirty_ = history_changed_ = changed = true;
  if (controls_.playing != before_.playing) {
    changed = true;
    steps_left_ = controls_.speed;
    last_replay_advance_ = Clock::now();
    // A replay played from its last cycle starts again from the first.
    if (!live() && controls_.playing && controls_.cycle_index >= controls_.cycle_count - 1)
      controls_.cycle_index = 0, world_dirty_ = history_changed_ = true;
  }
  if (controls_.speed != before_.speed) changed = true;
  if (controls_.step_clicked) {
    controls_.step_clicked = false;
    changed = true;
    if (live()) {
      step_once();
      world_dirty_ = true;  // the input changed the world: its frame shows the step
    } else {
      controls_.cycle_index = std::min(controls_.cycle_count - 1, controls_.cycle_index + 1);
      world_dirty_ = history_changed_ = true;
    }
  }
  if (controls_.deselect_clicked) {
    controls_.deselect_clicked = false;
    changed = true;
    select({});
  }
  if (controls_.playing && ended()) controls_.playing = false;
  before_ = controls_;
  return changed;
}

// [SECTION] selection

void Inspector::pick(double x, double y) {
  if (!has_layout_ || !layout_.box.contains({x, y})) return;  // the frame's own side panel, the margin
  const Vec2 w = layout_.view.to_world(render::PixelPos{x, y});
  const double px_per_l = layout_.view.to_pixels(1.0);
  // A contact when the click is within a few pixels of its point…
  double best = std::numeric_limits<double>::infinity();
  const FrameContact* nearest = nullptr;
  for (const FrameContact& c : frame_.contacts) {
    const double d = (c.point - w).norm() * px_per_l;
    if (d < best) best = d, nearest = &c;
  }
  if (nearest && best <= std::max(7.0, 0.2 * px_per_l)) {
    Selection s;
    s.kind = Selection::Kind::kContact;
    s.contact = {nearest->i, nearest->j};
    select(s);
    return;
  }
  // … otherwise the grain under it, or the nearest one within a lattice side.
  int grain = -1;
  double nearest_centroid = std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(frame_.grains.size()); ++i) {
    const std::vector<Vec2> v = frame_.vertices(i);
    bool inside = v.size() >= 3;
    for (std::size_t k = 0; k < v.size() && inside; ++k) {
      const Vec2 a = v[k], b = v[(k + 1) % v.size()];
      inside = (b - a).x() * (w - a).y() - (b - a).y() * (w - a).x() >= 0.0;
    }
    if (inside) {
      grain = i;
      break;
    }
    const double d = (frame_.grains[static_cast<std::size_t>(i)].position - w).norm();
    if (d < nearest_centroid && d <= 1.0) nearest_centroid = d, grain = i;
  }
  Selection s;
  if (grain >= 0) s.kind = Selection::Kind::kGrain, s.grain = grain;
  select(s);
}

void Inspector::select(Selection s) {
  selection_ = s;
  world_dirty_ = true;
  history_.clear();
  history_changed_ = true;
  if (s.kind != Selection::Kind::kContact) return;
  if (live()) {
    record_history();
  } else {
    for (const ContactSample& c : replay().history(s.contact)) history_.push_back(c);
  }
}

void Inspector::record_history() {
  const std::optional<ContactSample> c = sim().contact(selection_.contact);
  if (!c) return;
  history_.push_back(*c);
  while (history_.size() > o_.history_capacity) history_.pop_front();
  history_changed_ = true;
}

void Inspector::rebuild_plots() {
  history_changed_ = false;
  force_loop_ = render::Plot{};
  xi_plot_ = render::Plot{};
  if (selection_.kind != Selection::Kind::kContact || history_.empty()) return;
  std::vector<double> t, fn, ft, xi;
  for (const ContactSample& c : history_)
    t.push_back(c.t), fn.push_back(c.fn), ft.push_back(c.ft), xi.push_back(c.xi);
  // The sample of the shown frame: the newest one live; for a recorded run, the one nearest the
  // shown cycle end (its whole history is drawn).
  std::size_t now = history_.size() - 1;
  if (!live()) {
    for (std::size_t k = 0; k < t.size(); ++k)
      if (std::abs(t[k] - frame_.time) < std::abs(t[now] - frame_.time)) now = k;
    xi_plot_.vline(frame_.time);
  }
  const double mu = live() ? sim().mu() : replay().mu();
  force_loop_.x.label = "fₙ (kₙ ℓ)";
  force_loop_.y.label = "fₜ (kₙ ℓ)";
  force_loop_.x.min = 0.0;
  force_loop_.legend = render::LegendPos::kNone;
  force_loop_.line("", fn, ft);
  force_loop_.markers("", {fn[now]}, {ft[now]});
  if (std::isfinite(mu) && mu > 0.0) {  // the Coulomb limits |f_t| = μ f_n
    force_loop_.through(0.0, 0.0, 1.0, mu).ray = true;
    force_loop_.through(0.0, 0.0, 1.0, -mu).ray = true;
  }
  xi_plot_.x.label = "t (tₛ)";
  xi_plot_.y.label = "ξ (ℓ)";
  xi_plot_.legend = render::LegendPos::kNone;
  xi_plot_.line("", t, xi);
  xi_plot_.markers("", {t[now]}, {xi[now]});
}

void Inspector::update_panel_text() {
  controls_.status.clear();
  if (live()) {
    const World& w = sim().world();
    std::string line = "step " + std::to_string(w.step_count()) + ", t = " + format("%.6g", w.time()) + " tₛ";
    controls_.status.push_back(line);
    const std::string stage = sim().stage();
    if (!stage.empty())
      controls_.status.push_back("stage: " + stage +
                                 (sim().cycle() >= 0 ? ", cycle " + std::to_string(sim().cycle()) : ""));
    controls_.status.push_back(format("%.0f steps/s", steps_per_s_) +
                               format(", %.1f frames/s", frames_per_s_) +
                               format(", %.0f ms a frame", shown_frame_ms_));
    if (ended()) controls_.status.push_back("ended: " + sim().ended());
    controls_.can_play = !ended();
  } else {
    const int n = replay().cycles()[static_cast<std::size_t>(controls_.cycle_index)];
    controls_.status.push_back(replay().run().dir().string());
    controls_.status.push_back(std::to_string(controls_.cycle_count) + " recorded cycles");
    controls_.cycle_label = "cycle " + std::to_string(n) + " (" + std::to_string(controls_.cycle_index + 1) +
                            "/" + std::to_string(controls_.cycle_count) + ")";
    controls_.can_play = controls_.cycle_count > 1;
  }
  controls_.selection.clear();
  if (selection_.kind == Selection::Kind::kGrain &&
      selection_.grain < static_cast<int>(frame_.grains.size())) {
    const FrameGrain& g = frame_.grains[static_cast<std::size_t>(selection_.grain)];
    controls_.selection = "grain " + std::to_string(selection_.grain) + " at (" +
                          format("%.3f", g.position.x()) + ", " + format("%.3f", g.position.y()) + "), " +
                          std::to_string(g.coordination) + " contacts, mean stress " +
                          format("%.3g", g.mean_stress) + " kₙ";
  } else if (selection_.kind == Selection::Kind::kContact) {
    controls_.selection = "contact " + describe(selection_.contact);
    const FrameContact* c = nullptr;
    for (const FrameContact& k : frame_.contacts)
      if (k.i == selection_.contact.i && k.j == selection_.contact.j) c = &k;
    if (c)
      controls_.selection += ": fₙ = " + format("%.3g", c->fn) + ", fₜ = " + format("%.3g", c->ft) +
                             ", ξ = " + format("%.3g", c->xi) + (c->sliding ? ", sliding" : "");
    else
      controls_.selection += " (not in contact now)";
    controls_.selection += " · " + std::to_string(history_.size()) + " samples";
  }
  controls_.force_loop = selection_.kind == Selection::Kind::kContact ? &force_loop_ : nullptr;
  controls_.xi_plot = selection_.kind == Selection::Kind::kContact ? &xi_plot_ : nullptr;
}

// [SECTION] state

namespace {
std::string rect_json(const render::PixelRect& r, double dx = 0.0) {
  return "[" + format("%.1f", r.x0 + dx) + "," + format("%.1f", r.y0) + "," + format("%.1f", r.x1 + dx) +
         "," + format("%.1f", r.y1) + "]";
}
}  // namespace

std::string Inspector::state_json(std::uint64_t seq) const {
  std::string j = "{";
  const auto field = [&j](const char* key, const std::string& value) {
    if (j.size() > 1) j += ",";
    j += json_string(key) + ":" + value;
  };
  const auto flag = [](bool b) { return std::string(b ? "true" : "false"); };
  field("mode", json_string(live() ? "live" : "replay"));
  field("title", json_string(controls_.title));
  field("playing", flag(controls_.playing));
  field("can_play", flag(controls_.can_play));
  field("speed", std::to_string(controls_.speed));
  field("step", std::to_string(frame_.step));
  field("time", json_number(frame_.time));
  field("stage", json_string(frame_.hud.stage));
  field("cycle", std::to_string(frame_.hud.cycle));
  if (std::holds_alternative<std::unique_ptr<LiveSim>>(source_)) {
    const LiveSim& s = *std::get<std::unique_ptr<LiveSim>>(source_);
    field("sim_step", std::to_string(s.world().step_count()));
    field("ended", s.ended().empty() ? "null" : json_string(s.ended()));
  } else {
    const Replay& r = *std::get<std::unique_ptr<Replay>>(source_);
    field("replay", "{\"cycle_index\":" + std::to_string(controls_.cycle_index) +
                        ",\"cycles\":" + std::to_string(controls_.cycle_count) + ",\"cycle\":" +
                        std::to_string(r.cycles()[static_cast<std::size_t>(controls_.cycle_index)]) + "}");
  }
  std::string layers = "{";
  render::Layers l = controls_.layers;
  for (const std::string& name : render::ui::layer_names())
    layers +=
        (layers.size() > 1 ? "," : "") + json_string(name) + ":" + flag(*render::ui::layer_flag(l, name));
  field("layers", layers + "}");
  field("fill", json_string(render::to_string(controls_.layers.fill)));
  std::string sel = "null";
  if (selection_.kind == Selection::Kind::kGrain)
    sel = "{\"kind\":\"grain\",\"i\":" + std::to_string(selection_.grain) + "}";
  if (selection_.kind == Selection::Kind::kContact) {
    bool touching = false;
    for (const FrameContact& c : frame_.contacts)
      touching |= c.i == selection_.contact.i && c.j == selection_.contact.j;
    sel = "{\"kind\":\"contact\",\"i\":" + std::to_string(selection_.contact.i) +
          ",\"j\":" + std::to_string(selection_.contact.j) +
          ",\"name\":" + json_string(describe(selection_.contact)) + ",\"in_contact\":" + flag(touching) +
          "}";
  }
  field("selected", sel);
  field("history", std::to_string(history_.size()));
  field("seq", std::to_string(seq));
  field("input_applied", std::to_string(last_input_id_));
  field("size",
        "[" + std::to_string(o_.frame_width + o_.panel_width) + "," + std::to_string(o_.height) + "]");
  field("world_box", has_layout_ ? rect_json(layout_.box) : "null");
  // The shown frame's walls: each line's coordinate (y for bottom and top, x for left and right) and,
  // once a frame is laid out, the same in frame pixels (as /contacts gives its points); null where a
  // side has no wall.
  std::string walls = "{";
  for (int k = 0; k < kWallCount; ++k) {
    const std::optional<double>& at = frame_.walls[static_cast<std::size_t>(k)];
    std::string wall = "null";
    if (at) {
      wall = "{\"at\":" + json_number(*at);
      if (has_layout_) {
        const bool horizontal = k <= 1;
        const render::PixelPos p = layout_.view.to_pixel(horizontal ? Vec2(0.0, *at) : Vec2(*at, 0.0));
        wall += ",\"pixel\":" + format("%.1f", horizontal ? p.y : p.x);
      }
      wall += "}";
    }
    walls += (walls.size() > 1 ? "," : "") + json_string(to_string(static_cast<WallSide>(k))) + ":" + wall;
  }
  field("walls", walls + "}");
  field("frame_ms", format("%.1f", draw_ms_));
  field("world_ms", format("%.1f", world_ms_));
  field("panel_ms", format("%.1f", panel_ms_));
  field("encode_ms", format("%.1f", encode_ms_));
  field("input_ms", format("%.1f", input_ms_));
  std::string widgets = "{";
  for (const auto& [name, r] : controls_.widgets)
    widgets += (widgets.size() > 1 ? "," : "") + json_string(name) + ":" + rect_json(r, o_.frame_width);
  field("widgets", widgets + "}");
  return j + "}";
}

std::string Inspector::contacts_json() const {
  std::string j = "[";
  if (!has_layout_) return "[]";
  for (const FrameContact& c : frame_.contacts) {
    const render::PixelPos p = layout_.view.to_pixel(c.point);
    if (!layout_.box.contains(p)) continue;
    if (j.size() > 1) j += ",";
    j += "{\"i\":" + std::to_string(c.i) + ",\"j\":" + std::to_string(c.j) + ",\"x\":" + format("%.1f", p.x) +
         ",\"y\":" + format("%.1f", p.y) + ",\"fn\":" + json_number(c.fn) +
         ",\"sliding\":" + (c.sliding ? "true" : "false") + "}";
  }
  return j + "]";
}

}  // namespace ratchet::app::serve
