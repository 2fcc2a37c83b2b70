// The handlers' and the inspector's shared state (serve/exchange.h).
#include "serve/exchange.h"

namespace ratchet::app::serve {

std::optional<std::uint64_t> Exchange::push_input(InputEvent event) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return std::nullopt;
    event.id = next_input_id_++;
    event.received = std::chrono::steady_clock::now();
    // A move replaces a move queued just before it: the inspector only needs where the pointer is.
    if (event.kind == InputEvent::Kind::kMove && !inputs_.empty() &&
        inputs_.back().kind == InputEvent::Kind::kMove) {
      inputs_.back() = event;
    } else {
      if (inputs_.size() >= kMaxQueuedInputs) return std::nullopt;
      inputs_.push_back(event);
    }
    queued_.store(inputs_.size(), std::memory_order_relaxed);
  }
  input_cv_.notify_one();
  return event.id;
}

std::optional<PublishedFrame> Exchange::wait_frame(std::uint64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  requested_ = true;
  ++waiting_;
  const bool fresh = frame_cv_.wait_for(lock, timeout, [&] { return stopping_ || frame_.seq > after; });
  --waiting_;
  last_frame_request_ = std::chrono::steady_clock::now();
  if (!fresh || stopping_) return std::nullopt;
  PublishedFrame out;
  out.seq = frame_.seq, out.input_applied = frame_.input_applied;
  out.width = frame_.width, out.height = frame_.height;
  for (const FramePart& p : frame_.parts)
    if (p.seq > after) out.parts.push_back(p);
  return out;
}

std::string Exchange::state_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

std::string Exchange::contacts_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return contacts_;
}

std::vector<InputEvent> Exchange::take_inputs() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<InputEvent> out(inputs_.begin(), inputs_.end());
  inputs_.clear();
  queued_.store(0, std::memory_order_relaxed);
  return out;
}

void Exchange::wait_input(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  input_cv_.wait_for(lock, timeout, [&] { return stopping_ || !inputs_.empty(); });
}

void Exchange::publish(std::vector<FramePart> changed, std::uint64_t input_applied, int width, int height,
                       std::string state_json, std::string contacts_json) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_.seq += 1;
    frame_.input_applied = input_applied;
    frame_.width = width, frame_.height = height;
    for (FramePart& p : changed) {
      p.seq = frame_.seq;
      bool replaced = false;
      for (FramePart& q : frame_.parts)
        if (q.name == p.name) q = p, replaced = true;
      if (!replaced) frame_.parts.push_back(std::move(p));
    }
    state_ = std::move(state_json);
    contacts_ = std::move(contacts_json);
  }
  frame_cv_.notify_all();
}

void Exchange::set_state(std::string state_json) {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = std::move(state_json);
}

std::uint64_t Exchange::frame_seq() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frame_.seq;
}

double Exchange::seconds_since_frame_request() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!requested_) return 1e9;
  if (waiting_ > 0) return 0.0;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - last_frame_request_).count();
}

void Exchange::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  frame_cv_.notify_all();
  input_cv_.notify_all();
}

}  // namespace ratchet::app::serve
