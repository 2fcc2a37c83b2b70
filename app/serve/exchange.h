// What the HTTP handlers and the inspector thread share, behind one mutex: the queue of input
// events (handlers push, the inspector takes), the parts of the last published frame (the
// inspector publishes, long-polling handlers wait for a newer one) and the JSON state and contact
// list that go with it. Nothing else crosses threads: every ImGui, OpenGL and World call stays on
// the inspector thread.
//
// A frame is made of parts (the world, the panel), each a JPEG of its own rectangle of the frame,
// each with the seq of the frame that last changed it. A publication carries only the parts that
// changed; a handler answers `after` with the newest version of every part changed since, so a
// page that keeps the parts it was sent always has the whole frame of the seq it was answered.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace ratchet::app::serve {

/// A pointer event from the browser, in frame pixels (origin top-left, y down).
struct InputEvent {
  enum class Kind { kMove, kDown, kUp, kWheel, kLeave };
  Kind kind = Kind::kMove;
  double x = 0.0, y = 0.0;
  double wheel = 0.0;                              ///< kWheel: steps, + = away from the user (scroll up)
  std::uint64_t id = 0;                            ///< set by Exchange::push_input, increasing from 1
  std::chrono::steady_clock::time_point received;  ///< set by Exchange::push_input
};

/// One rectangle of the frame as a JPEG: where it goes (frame pixels) and when it last changed.
struct FramePart {
  std::string name;  ///< "world", "panel"
  int x = 0, y = 0, width = 0, height = 0;
  std::uint64_t seq = 0;  ///< the frame that last changed it (set by Exchange::publish)
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;
};

/// A frame as a handler answers it: the parts changed since the seq it was asked for.
struct PublishedFrame {
  std::uint64_t seq = 0;            ///< increasing from 1
  std::uint64_t input_applied = 0;  ///< the id of the last input event whose effect it shows
  int width = 0, height = 0;        ///< the whole frame (unit: px)
  std::vector<FramePart> parts;     ///< the changed parts (none: the picture is the same)
};

class Exchange {
 public:
  static constexpr std::size_t kMaxQueuedInputs = 256;

  // [SECTION] HTTP side
  /// Queues an event; consecutive moves are merged. Returns its id, or nullopt when the queue is
  /// full (the inspector is not keeping up) or the server is stopping.
  std::optional<std::uint64_t> push_input(InputEvent event);
  /// The latest frame once its seq is above `after`, with the parts changed after `after`; nullopt
  /// after `timeout` without one, or when the server stops.
  std::optional<PublishedFrame> wait_frame(std::uint64_t after, std::chrono::milliseconds timeout);
  std::string state_json() const;
  std::string contacts_json() const;

  // [SECTION] inspector side
  /// Every queued event, oldest first.
  std::vector<InputEvent> take_inputs();
  /// Whether events are queued (cheap: checked between simulation steps).
  bool has_input() const { return queued_.load(std::memory_order_relaxed) > 0; }
  /// Waits up to `timeout` for an event (or stop).
  void wait_input(std::chrono::milliseconds timeout);
  /// Publishes a frame of `width` × `height` pixels: the parts that changed (replacing the parts
  /// of the same name; the others stay as they were), with its state and contact list; wakes the
  /// waiting handlers.
  void publish(std::vector<FramePart> changed, std::uint64_t input_applied, int width, int height,
               std::string state_json, std::string contacts_json);
  /// Replaces the state alone (no new frame: nobody is watching, or nothing was drawn).
  void set_state(std::string state_json);
  std::uint64_t frame_seq() const;
  /// Seconds since a handler last asked for a frame: 0 while one waits, a large value before the
  /// first request.
  double seconds_since_frame_request() const;

  // [SECTION] both
  void stop();
  bool stopping() const { return stopping_.load(); }

 private:
  mutable std::mutex mutex_;
  std::condition_variable frame_cv_, input_cv_;
  std::deque<InputEvent> inputs_;
  std::atomic<std::size_t> queued_{0};
  std::uint64_t next_input_id_ = 1;
  PublishedFrame frame_;  // every part, each as last changed
  std::string state_ = "{}", contacts_ = "[]";
  std::chrono::steady_clock::time_point last_frame_request_{};
  bool requested_ = false;
  int waiting_ = 0;  // handlers inside wait_frame()
  std::atomic<bool> stopping_{false};
};

}  // namespace ratchet::app::serve
