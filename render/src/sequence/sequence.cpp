// Sequence: caller → (bounded queue of Frames) → render thread → (bounded queue of Images) →
// encoder threads → frame_%06d.png. The caller's thread never draws or encodes.
#include "ratchet/render/sequence.h"

#include <chrono>
#include <cstdio>

namespace ratchet::render {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Sequence::Sequence(SequenceOptions options) : options_(std::move(options)) {
  if (options_.queue < 1) throw RenderError("Sequence: the queue must hold at least one frame");
  if (options_.encoders < 0) throw RenderError("Sequence: the number of encoder threads must be >= 0");
  if (options_.width < 1 || options_.height < 1 || options_.width > Canvas::kMaxSide || options_.height > Canvas::kMaxSide)
    throw RenderError("Sequence: frame size " + std::to_string(options_.width) + " x " + std::to_string(options_.height) +
                      " is out of range 1.." + std::to_string(Canvas::kMaxSide));
  std::error_code ec;
  std::filesystem::create_directories(options_.directory, ec);
  if (ec || !std::filesystem::is_directory(options_.directory))
    throw RenderError("Sequence: cannot create " + options_.directory.string() + ": " + ec.message());
  next_index_ = options_.first_index;
  render_thread_ = std::thread([this] { render_loop(); });
  for (int k = 0; k < options_.encoders; ++k) encoders_.emplace_back([this] { encode_loop(); });
}

Sequence::~Sequence() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw; finish() reports errors to whoever calls it
  }
}

std::filesystem::path Sequence::path_of(int index) const {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.png", index);
  return options_.directory / name;
}

void Sequence::fail(std::exception_ptr e) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_) error_ = e;
  closing_ = true;
  room_.notify_all(), work_.notify_all(), images_.notify_all();
}

void Sequence::rethrow() {
  if (error_) std::rethrow_exception(error_);
}

void Sequence::push(Frame frame) {
  std::unique_lock<std::mutex> lock(mutex_);
  rethrow();
  if (closing_) throw std::logic_error("Sequence::push after finish()");
  const auto t0 = std::chrono::steady_clock::now();
  room_.wait(lock, [&] { return error_ || static_cast<int>(frames_.size()) < options_.queue; });
  stats_.push_wait_seconds += since(t0);
  rethrow();
  frames_.emplace_back(next_index_++, std::move(frame));
  work_.notify_one();
}

void Sequence::render_loop() {
  try {
    Canvas canvas(options_.width, options_.height, options_.theme);  // created here: its thread
    Image image;
    for (;;) {
      std::pair<int, Frame> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        work_.wait(lock, [&] { return error_ || !frames_.empty() || closing_; });
        if (error_ || (frames_.empty() && closing_)) break;
        job = std::move(frames_.front());
        frames_.pop_front();
        room_.notify_all();
      }
      const auto t0 = std::chrono::steady_clock::now();
      canvas.begin();
      draw_frame(canvas, job.second, options_.layers);
      canvas.end(image);
      const double drawn = since(t0);
      if (options_.encoders == 0) {  // no encoder threads: encode here
        const auto t1 = std::chrono::steady_clock::now();
        write_file_atomic(path_of(job.first), encode_png(image, options_.png));
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.render_seconds += drawn, stats_.encode_seconds += since(t1), ++stats_.written;
        continue;
      }
      std::unique_lock<std::mutex> lock(mutex_);
      stats_.render_seconds += drawn;
      // At most two images per encoder in flight: memory stays bounded.
      room_.wait(lock, [&] { return error_ || static_cast<int>(encoded_.size()) < 2 * options_.encoders; });
      if (error_) break;
      encoded_.push_back({job.first, std::move(image)});
      image = Image{};
      images_.notify_one();
    }
  } catch (...) {
    fail(std::current_exception());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  render_done_ = true;
  images_.notify_all();
  room_.notify_all();
}

void Sequence::encode_loop() {
  try {
    for (;;) {
      Encoded job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        images_.wait(lock, [&] { return error_ || !encoded_.empty() || render_done_; });
        if (error_ || encoded_.empty()) return;
        job = std::move(encoded_.front());
        encoded_.pop_front();
        room_.notify_all();
      }
      const auto t0 = std::chrono::steady_clock::now();
      write_file_atomic(path_of(job.index), encode_png(job.image, options_.png));
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.encode_seconds += since(t0);
      ++stats_.written;
    }
  } catch (...) {
    fail(std::current_exception());
  }
}

void Sequence::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) {
      rethrow();
      return;
    }
    closing_ = true;
    work_.notify_all();
  }
  if (render_thread_.joinable()) render_thread_.join();
  for (std::thread& t : encoders_)
    if (t.joinable()) t.join();
  std::lock_guard<std::mutex> lock(mutex_);
  finished_ = true;
  rethrow();
}

SequenceStats Sequence::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace ratchet::render
