// Frames written while `ratchet run` steps (commands/run_frames.h).
#include "commands/run_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <system_error>
#include <vector>

#include "commands/frame_layers.h"
#include "io/text.h"

namespace ratchet::app {

const char* const kFramesHeader =
    "# one row per frame: frame is the number of frames/frame_%06d.png; t in t_s; stage, cycle (0-based), "
    "t_over_t0 (time in the stage / t0), sigma1_over_p0, gamma, phi: the frame's HUD (empty: not known); "
    "xmin, ymin, xmax, ymax in l: the frame's bounds (its walls, the grains' extent on a side without one); "
    "the first frame's bounds are the view of every frame, widened for a frame reaching beyond them\n"
    "step,frame,t,stage,cycle,t_over_t0,sigma1_over_p0,gamma,phi,xmin,ymin,xmax,ymax\n";

namespace fs = std::filesystem;

void RunFrames::remove_from(const fs::path& dir, int first) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (!f.starts_with("frame_")) continue;
    if (f.find(".png.tmp.") != std::string::npos) {
      stale.push_back(e.path());
      continue;
    }
    if (!f.ends_with(".png")) continue;
    char* end = nullptr;
    const long n = std::strtol(f.c_str() + 6, &end, 10);
    if (end != f.c_str() + 6 && std::string_view(end) == ".png" && n >= first) stale.push_back(e.path());
  }
  for (const fs::path& p : stale) fs::remove(p, ec);
}

RunFrames::RunFrames(const OutputDef& output, const World& world, const fs::path& run_dir, int first_index,
                     std::optional<std::array<double, 4>> camera)
    : output_(&output),
      camera_(camera),
      shapes_(share_shapes(world)),
      next_index_(first_index),
      width_(output.frames_width),
      height_(output.frames_height) {
  render::SequenceOptions so;
  so.directory = directory(run_dir);
  so.width = output.frames_width, so.height = output.frames_height;
  // The names were checked by the scene loader. The fill's colour range is fitted to each frame: a
  // run being written cannot know the range of the whole sequence (`ratchet render` fixes it).
  so.layers = frame_layers(output.frames_layers, output.frames_fill, 500.0, "output.frames_layers",
                           "output.frames_fill");
  so.first_index = first_index;
  // The simulation comes first: on a machine busy with other jobs, drawing and encoding take the
  // cycles the stepping thread leaves (the queue still bounds how far they may fall behind).
  so.nice = 10;
  sequence_ = std::make_unique<render::Sequence>(std::move(so));
  if (camera_) sequence_->hold_view(*camera_);
}

std::optional<std::array<double, 4>> RunFrames::camera_of(const std::string& rows) {
  for (std::size_t at = 0; at < rows.size();) {
    const std::size_t end = std::min(rows.find('\n', at), rows.size());
    if (rows[at] >= '0' && rows[at] <= '9') {
      // The first data row: its last four fields of 13.
      const std::vector<std::string> fields =
          io::text::split_commas(std::string_view(rows).substr(at, end - at));
      if (fields.size() != 13) return std::nullopt;
      std::array<double, 4> box{};
      for (std::size_t k = 0; k < 4; ++k) {
        const std::string& v = fields[9 + k];
        char* stop = nullptr;
        box[k] = std::strtod(v.c_str(), &stop);
        if (v.empty() || *stop != '\0' || !std::isfinite(box[k])) return std::nullopt;
      }
      return box;
    }
    at = end + 1;
  }
  return std::nullopt;
}

bool RunFrames::due_in_cycle(const World& world, const Experiment* exp) const {
  const std::int64_t n = output_->frames_per_cycle;
  if (n <= 0 || !exp || !exp->cycling()) return false;
  const Protocol& p = exp->protocol();
  const std::int64_t spc = p.steps_per_cycle(), steps = p.stage_steps(world);
  if (steps <= 0) return false;  // the stage's start: due() after the events
  // Frame k of a cycle at in-cycle step ceil(k spc / n): s is one iff an integer k lies in
  // ((s − 1) n / spc, s n / spc], i.e. floor(s n / spc) moved on. s = 0 is a cycle's end (k = 0 of
  // the next, or the end of the last cycle).
  const std::int64_t s = steps % spc;
  return s == 0 || (s * n) / spc > ((s - 1) * n) / spc;
}

bool RunFrames::due(const World& world, const Experiment* exp) const {
  if (output_->frames_every > 0 && world.step_count() % output_->frames_every == 0) return true;
  return output_->frames_per_cycle > 0 && exp && exp->cycling() && exp->protocol().stage_steps(world) == 0;
}

void RunFrames::push(const World& world, const Experiment* exp, std::string& rows) {
  using namespace io::text;
  Frame f = exp ? make_frame(world, exp->frame_reference(world), shapes_) : make_frame(world, {}, shapes_);
  const std::array<double, 4> bounds = f.bounds();
  if (!camera_) camera_ = bounds, sequence_->hold_view(bounds);
  const FrameHud& h = f.hud;
  const auto num = [&rows](double v) {
    rows += ',';
    if (std::isfinite(v)) append17(rows, v);
  };
  rows += std::to_string(world.step_count()) + ',' + std::to_string(next_index_);
  num(world.time());
  rows += ',' + h.stage + ',' + (h.cycle >= 0 ? std::to_string(h.cycle) : std::string());
  for (const double v : {h.t_over_t0, h.sigma1_over_p0, h.gamma, h.phi}) num(v);
  for (const double v : bounds) num(v);
  rows += '\n';
  sequence_->push(std::move(f));
  ++next_index_;
}

}  // namespace ratchet::app
