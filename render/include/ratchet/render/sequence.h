// render::Sequence: PNG sequences written off the simulation thread. The engine thread only
// pushes Frames into a bounded queue; a render thread draws them on its own Canvas, and encoder
// threads deflate and write frame_%06d.png. Plus assemble_mp4: a sequence → an H.264 video with
// ffmpeg, when ffmpeg is installed.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "ratchet/render/canvas.h"
#include "ratchet/render/layers.h"
#include "ratchet/render/png.h"
#include "ratchet/sim/core/result.h"

namespace ratchet::render {

struct SequenceOptions {
  std::filesystem::path directory;  ///< where frame_%06d.png go (created if needed)
  int width = 1280, height = 960;   ///< (unit: px)
  Theme theme = Theme::kLight;
  Layers layers;
  PngOptions png{.level = 3};  ///< frames: fast deflate (flat colours compress well anyway)
  int queue = 4;               ///< Frames waiting to be drawn; push() blocks beyond (back-pressure)
  int encoders = 1;            ///< PNG encoder threads, besides the render thread
  int first_index = 0;         ///< number of the first frame's file
  /// Niceness added to the render and encoder threads (and llvmpipe's threads, which they start),
  /// 0 … 19: beside a simulation on a busy machine, the drawing yields to the stepping thread.
  int nice = 0;
};

/// What a sequence has done so far.
struct SequenceStats {
  int written = 0;               ///< PNG files written
  double render_seconds = 0;     ///< drawing and read-back, summed over frames (render thread)
  double encode_seconds = 0;     ///< encoding and writing, summed over frames (encoder threads)
  double push_wait_seconds = 0;  ///< time push() spent waiting for room in the queue (caller's thread)
};

class Sequence {
 public:
  /// Starts the threads. Throws RenderError if the directory cannot be created or the options are
  /// invalid; a canvas failure on the render thread is rethrown by push() or finish().
  explicit Sequence(SequenceOptions options);
  /// finish(), swallowing errors (call finish() to see them).
  ~Sequence();
  Sequence(const Sequence&) = delete;
  Sequence& operator=(const Sequence&) = delete;

  /// Queues a frame; it will be file number first_index + (frames pushed before it). Blocks while
  /// the queue is full. Rethrows the first error of the render or encoder threads.
  void push(Frame frame);
  /// Sets the layers' view_at_least for every frame (SequenceOptions::layers); only before the first
  /// push (a logic_error after it: frames already drawn would have another view).
  void hold_view(std::array<double, 4> box);
  /// Blocks until every frame pushed so far is written (the threads go on), then rethrows the
  /// first error of the threads. A run calls it before a checkpoint, so that a checkpoint never
  /// counts a frame that is not on disk.
  void wait();
  /// Draws and writes everything queued, stops the threads, rethrows the first error.
  void finish();
  SequenceStats stats() const;
  /// The file of frame number `index`: directory / frame_%06d.png.
  std::filesystem::path path_of(int index) const;

 private:
  struct Impl;  // the queues and the threads (sequence.cpp)
  std::unique_ptr<Impl> impl_;
};

/// Assembles directory/frame_%06d.png into `output` (default: directory/../<directory name>.mp4)
/// at `fps` frames per second, with ffmpeg (H.264, yuv420p). Returns the video's path, or a
/// one-line reason: ffmpeg not installed (not on PATH), no frames, or ffmpeg's failure.
Result<std::filesystem::path> assemble_mp4(const std::filesystem::path& directory, double fps,
                                           std::optional<std::filesystem::path> output = std::nullopt);

/// The full path of `program` on PATH, or empty.
std::filesystem::path find_on_path(const std::string& program);

}  // namespace ratchet::render
