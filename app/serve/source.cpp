// The live simulation and the replayed run behind `ratchet serve` (serve/source.h).
#include "serve/source.h"

#include <algorithm>
#include <cstdlib>
#include <limits>

#include "commands/commands.h"

namespace ratchet::app::serve {

std::string describe(ContactKey key) {
  if (key.j >= 0) return std::to_string(key.i) + "–" + std::to_string(key.j);
  return std::to_string(key.i) + "–" + to_string(static_cast<WallSide>(-1 - key.j)) + " wall";
}

namespace {

SceneFile load(const std::string& path) {
  SceneFile file = load_scene_file(path);
  // Nothing is written: keep only what the HUD reads (the strain set, γ and Φ at cycle ends).
  file.output.series_every = 0;
  file.output.cycle_contacts = false;
  file.output.track.clear();
  file.output.track_auto = 0;
  file.output.cycles = file.protocol.has_value();
  return file;
}

World build(const SceneFile& file) {
  auto made = World::create(file.scene);
  if (!made) throw UsageError(file.path + ": " + made.error());
  return std::move(made).value();
}

}  // namespace

// [SECTION] live

LiveSim::LiveSim(const std::string& scene_path, int threads)
    : file_(std::make_unique<SceneFile>(load(scene_path))), world_(build(*file_)) {
  world_.set_threads(threads);
  if (file_->protocol) {
    Result<Protocol> p = Protocol::create(*file_->protocol, file_->scene);
    if (!p) throw UsageError(scene_path + ": " + p.error());
    exp_.emplace(*file_, std::move(p).value());
    world_.record_ended_contacts(true);
    exp_->start(world_, rows_);
    rows_.clear();
  }
  shapes_ = share_shapes(world_);
}

bool LiveSim::step() {
  if (!ended_.empty()) return false;
  if (exp_) exp_->protocol().prepare(world_);
  if (!world_.step()) {
    ended_ = "numerical failure: " + world_.failure()->message;
    return true;
  }
  after_step();
  return true;
}

std::int64_t LiveSim::advance(std::int64_t steps, const std::function<bool()>& after_each) {
  if (!ended_.empty() || steps <= 0) return 0;
  std::int64_t taken = 0;
  if (exp_) exp_->protocol().prepare(world_);
  const bool healthy = world_.advance(steps, [&] {
    ++taken;
    after_step();
    const bool more = after_each();
    if (!more || !ended_.empty() || taken == steps) return false;
    if (exp_) exp_->protocol().prepare(world_);  // the next step's loads
    return true;
  });
  if (!healthy) {
    ended_ = "numerical failure: " + world_.failure()->message;
    ++taken;  // the failed step, as step() counts it
  }
  return taken;
}

void LiveSim::after_step() {
  if (exp_) {
    try {
      const ProtocolEvents ev = exp_->after_step(world_, rows_);
      if (ev.failed)
        ended_ = "the stage failed: " + exp_->protocol().failure();
      else if (exp_->protocol().done())
        ended_ = "the protocol is done";
    } catch (const std::exception& e) {  // a measurement that cannot be taken (the strain set)
      ended_ = e.what();
    }
    rows_.clear();
  } else if (world_.step_count() >= file_->steps) {
    ended_ = "the scene's run is done (" + std::to_string(file_->steps) + " steps)";
  }
}

Frame LiveSim::frame() const {
  return make_frame(world_, exp_ ? exp_->frame_reference(world_) : FrameReference{}, shapes_);
}

std::optional<ContactSample> LiveSim::contact(ContactKey key) const {
  std::optional<ContactSample> out;
  world_.for_each_contact([&](const ContactView& c) {
    if (out || c.i != key.i || c.j != key.j) return;
    out = ContactSample{world_.time(), c.fn, c.ft, c.plastic_slip(), c.sliding};
  });
  return out;
}

std::int64_t LiveSim::history_interval() const {
  if (exp_ && exp_->cycling()) return std::max<std::int64_t>(1, exp_->protocol().steps_per_cycle() / 1000);
  return 5;
}

std::string LiveSim::stage() const {
  if (!exp_) return "";
  return exp_->protocol().done() ? "done" : exp_->protocol().stage().name;
}

int LiveSim::cycle() const {
  return exp_ && exp_->cycling() ? exp_->protocol().cycle(world_) : -1;
}

double LiveSim::mu() const {
  return file_->scene.friction ? file_->scene.friction->mu : 0.0;
}

// [SECTION] replay

Replay::Replay(const std::string& dir) : run_(dir) {
  // A run still going has its tables under working names until its first checkpoint of cycling.
  const bool running = run_.status() == "running";
  // A replay steps through cycle ends (cycle_grains.csv); a run without a protocol has none.
  if (!run_.scene().protocol)
    throw UsageError(dir +
                     ": a run without a [protocol] has no cycle ends to replay; `ratchet serve SCENE` runs "
                     "its scene live, `ratchet render " +
                     dir + "` draws its recorded states");
  if (!running || run_.has("cycle_grains.csv")) cycles_ = run_.frame_cycles();
  if (cycles_.empty())
    throw UsageError(
        running ? dir +
                      ": the run is still running (run.json) and has recorded no cycle end yet; "
                      "serve it again once it has"
                : dir + ": no recorded cycles to replay (the run needs [output] cycle_contacts = true)");
  run_.warn_if_unfinished("serve");
}

const Frame& Replay::frame(int index) {
  index = std::clamp(index, 0, static_cast<int>(cycles_.size()) - 1);
  if (index != cached_) {
    frame_ = run_.cycle_frame(cycles_[static_cast<std::size_t>(index)]);
    cached_ = index;
  }
  return frame_;
}

namespace {
// A contact's other end as the tables write it: a grain id, or a wall side's name.
int other_end(const std::string& text) {
  for (int k = 0; k < kWallCount; ++k)
    if (text == to_string(static_cast<WallSide>(k))) return -1 - k;
  return std::atoi(text.c_str());
}
}  // namespace

std::vector<ContactSample> Replay::history(ContactKey key) const {
  std::vector<ContactSample> out;
  const double dt = run_.scene().scene.dt;
  if (run_.has("tracked.csv")) {
    const CsvTable& t = run_.table("tracked.csv");
    const std::size_t ct = t.col("t"), ci = t.col("i"), cj = t.col("j"), cfn = t.col("fn"), cft = t.col("ft"),
                      cxi = t.col("xi"), cs = t.col("sliding");
    for (std::size_t r = 0; r < t.size(); ++r)
      if (std::atoi(t.text(r, ci).c_str()) == key.i && other_end(t.text(r, cj)) == key.j)
        out.push_back({t.num(r, ct), t.num(r, cfn), t.num(r, cft), t.num(r, cxi), t.text(r, cs) == "1"});
    if (!out.empty()) return out;
  }
  if (!run_.has("cycle_contacts.csv")) return out;
  const CsvTable& c = run_.table("cycle_contacts.csv");
  const std::size_t cs = c.col("step"), ci = c.col("i"), cj = c.col("j"), cfn = c.col("fn"),
                    cft = c.col("ft"), cxi = c.col("xi"), csl = c.col("sliding");
  for (std::size_t r = 0; r < c.size(); ++r)
    if (std::atoi(c.text(r, ci).c_str()) == key.i && other_end(c.text(r, cj)) == key.j)
      out.push_back({c.num(r, cs) * dt, c.num(r, cfn), c.num(r, cft), c.num(r, cxi), c.text(r, csl) == "1"});
  return out;
}

double Replay::mu() const {
  return run_.mu();
}

}  // namespace ratchet::app::serve
