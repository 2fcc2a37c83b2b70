// Sequence: caller → (bounded queue of Frames) → render thread → (bounded queue of Images) →
// encoder threads → frame_%06d.png. The caller's thread never draws or encodes.
#include "ratchet/render/sequence.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ratchet::render {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
/// Lowers the calling thread's priority (Linux: niceness is per thread, and threads it starts
/// inherit it). Best effort: a failure leaves the priority as it was.
void nice_this_thread(int nice) {
  if (nice > 0) (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), nice);
}
}  // namespace

struct Sequence::Impl {
  struct Encoded {
    int index = 0;
    Image image;
  };

  explicit Impl(SequenceOptions o) : options(std::move(o)), next_index(options.first_index) {}

  std::filesystem::path path_of(int index) const {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", index);
    return options.directory / name;
  }
  void fail(std::exception_ptr e);
  void rethrow() const {
    if (error) std::rethrow_exception(error);
  }
  void render_loop();
  void encode_loop();

  SequenceOptions options;
  mutable std::mutex mutex;
  std::condition_variable room;              // frames or encoded shrank (or an error)
  std::condition_variable work;              // a frame arrived, or closing
  std::condition_variable images;            // an image arrived, or the render thread is done
  std::condition_variable written;           // a file was written (or an error)
  std::deque<std::pair<int, Frame>> frames;  // waiting to be drawn
  std::deque<Encoded> encoded;               // drawn, waiting to be encoded
  int next_index = 0;
  bool closing = false, render_done = false, finished = false;
  std::exception_ptr error;
  SequenceStats stats;
  std::thread render_thread;
  std::vector<std::thread> encoders;
};

void Sequence::Impl::fail(std::exception_ptr e) {
  std::lock_guard<std::mutex> lock(mutex);
  if (!error) error = e;
  closing = true;
  room.notify_all(), work.notify_all(), images.notify_all(), written.notify_all();
}

void Sequence::Impl::render_loop() {
  nice_this_thread(options.nice);
  try {
    Canvas canvas(options.width, options.height, options.theme);  // created here: its thread
    Image image;
    for (;;) {
      std::pair<int, Frame> job;
      {
        std::unique_lock<std::mutex> lock(mutex);
        work.wait(lock, [&] { return error || !frames.empty() || closing; });
        if (error || (frames.empty() && closing)) break;
        job = std::move(frames.front());
        frames.pop_front();
        room.notify_all();
      }
      const auto t0 = std::chrono::steady_clock::now();
      canvas.begin();
      draw_frame(canvas, job.second, options.layers);
      canvas.end(image);
      const double drawn = since(t0);
      if (options.encoders == 0) {  // no encoder threads: encode here
        const auto t1 = std::chrono::steady_clock::now();
        write_file_atomic(path_of(job.first), encode_png(image, options.png));
        std::lock_guard<std::mutex> lock(mutex);
        stats.render_seconds += drawn, stats.encode_seconds += since(t1), ++stats.written;
        written.notify_all();
        continue;
      }
      std::unique_lock<std::mutex> lock(mutex);
      stats.render_seconds += drawn;
      // At most two images per encoder in flight: memory stays bounded.
      room.wait(lock, [&] { return error || static_cast<int>(encoded.size()) < 2 * options.encoders; });
      if (error) break;
      encoded.push_back({job.first, std::move(image)});
      image = Image{};
      images.notify_one();
    }
  } catch (...) {
    fail(std::current_exception());
  }
  std::lock_guard<std::mutex> lock(mutex);
  render_done = true;
  images.notify_all();
  room.notify_all();
}

void Sequence::Impl::encode_loop() {
  nice_this_thread(options.nice);
  try {
    for (;;) {
      Encoded job;
      {
        std::unique_lock<std::mutex> lock(mutex);
        images.wait(lock, [&] { return error || !encoded.empty() || render_done; });
        if (error || encoded.empty()) return;
        job = std::move(encoded.front());
        encoded.pop_front();
        room.notify_all();
      }
      const auto t0 = std::chrono::steady_clock::now();
      write_file_atomic(path_of(job.index), encode_png(job.image, options.png));
      std::lock_guard<std::mutex> lock(mutex);
      stats.encode_seconds += since(t0);
      ++stats.written;
      written.notify_all();
    }
  } catch (...) {
    fail(std::current_exception());
  }
}

Sequence::Sequence(SequenceOptions options) {
  const SequenceOptions& o = options;
  if (o.queue < 1) throw RenderError("Sequence: the queue must hold at least one frame");
  if (o.encoders < 0) throw RenderError("Sequence: the number of encoder threads must be >= 0");
  if (o.nice < 0 || o.nice > 19) throw RenderError("Sequence: nice must be in 0..19");
  if (o.width < 1 || o.height < 1 || o.width > Canvas::kMaxSide || o.height > Canvas::kMaxSide)
    throw RenderError("Sequence: frame size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                      " is out of range 1.." + std::to_string(Canvas::kMaxSide));
  std::error_code ec;
  std::filesystem::create_directories(o.directory, ec);
  if (ec || !std::filesystem::is_directory(o.directory))
    throw RenderError("Sequence: cannot create " + o.directory.string() + ": " +
                      (ec ? ec.message() : std::string("a file is in the way")));
  impl_ = std::make_unique<Impl>(std::move(options));
  Impl* m = impl_.get();
  m->render_thread = std::thread([m] { m->render_loop(); });
  for (int k = 0; k < m->options.encoders; ++k) m->encoders.emplace_back([m] { m->encode_loop(); });
}

Sequence::~Sequence() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw; finish() reports errors to whoever calls it
  }
}

std::filesystem::path Sequence::path_of(int index) const {
  return impl_->path_of(index);
}

void Sequence::push(Frame frame) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  m.rethrow();
  if (m.closing) throw std::logic_error("Sequence::push after finish()");
  const auto t0 = std::chrono::steady_clock::now();
  m.room.wait(lock, [&] { return m.error || static_cast<int>(m.frames.size()) < m.options.queue; });
  m.stats.push_wait_seconds += since(t0);
  m.rethrow();
  m.frames.emplace_back(m.next_index++, std::move(frame));
  m.work.notify_one();
}

void Sequence::hold_view(std::array<double, 4> box) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  if (m.next_index != m.options.first_index) throw std::logic_error("Sequence::hold_view after a push");
  m.options.layers.view_at_least = box;
}

void Sequence::wait() {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  m.written.wait(lock, [&] { return m.error || m.stats.written == m.next_index - m.options.first_index; });
  m.rethrow();
}

void Sequence::finish() {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    if (m.finished) {
      m.rethrow();
      return;
    }
    m.closing = true;
    m.work.notify_all();
  }
  if (m.render_thread.joinable()) m.render_thread.join();
  for (std::thread& t : m.encoders)
    if (t.joinable()) t.join();
  std::lock_guard<std::mutex> lock(m.mutex);
  m.finished = true;
  m.rethrow();
}

SequenceStats Sequence::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace ratchet::render
